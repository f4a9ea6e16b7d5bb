#!/usr/bin/env bash
# Build (once) and cache the SeaweedFS `weed` binary that the S3 push/pull tests serve on loopback.
#
# The binary is ~233 MB and takes ~6 min to build cold, so it lives OUTSIDE the repo, in
# ${TACTIC_CACHE:-~/.cache/tactic}/weed. `go install` refuses SeaweedFS's replace directive, so we
# download the module source through the Go module proxy and `go build` inside it.
#
# Usage: scripts/seaweedfs.sh            # prints the path of the cached binary (builds it if missing)
set -euo pipefail

VERSION=${SEAWEEDFS_VERSION:-v0.0.0-20261109003541-7506e5f91cd6}
CACHE=${TACTIC_CACHE:-$HOME/.cache/tactic}
BIN="$CACHE/weed"
STAMP="$CACHE/weed.version"

if [ -x "$BIN" ] && [ "$(cat "$STAMP" 2>/dev/null)" = "$VERSION" ]; then
  echo "$BIN"
  exit 0
fi
command -v go >/dev/null || { echo "[seaweedfs] the Go toolchain is needed to build SeaweedFS (go not on PATH)" >&2; exit 1; }
mkdir -p "$CACHE"
# Serialise concurrent builds (two test sessions, or CI's bootstrap and a test fixture).
exec 9>"$CACHE/weed.lock"
flock 9
if [ -x "$BIN" ] && [ "$(cat "$STAMP" 2>/dev/null)" = "$VERSION" ]; then
  echo "$BIN"
  exit 0
fi
echo "[seaweedfs] downloading github.com/seaweedfs/seaweedfs@$VERSION through the Go module proxy" >&2
DIR=$(go mod download -json "github.com/seaweedfs/seaweedfs@$VERSION" \
  | sed -n 's/^[[:space:]]*"Dir": "\(.*\)",\{0,1\}$/\1/p')
[ -n "$DIR" ] && [ -d "$DIR" ] || { echo "[seaweedfs] go mod download printed no Dir" >&2; exit 1; }
echo "[seaweedfs] building $BIN from $DIR (about 6 minutes cold)" >&2
(cd "$DIR" && GOFLAGS=-mod=mod go build -o "$BIN.tmp" ./weed)
mv -f "$BIN.tmp" "$BIN"
echo "$VERSION" > "$STAMP"
echo "$BIN"
