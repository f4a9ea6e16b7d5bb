# Two entry points (README "Quick start"): `make demo` runs the main job, `make test` the test suite.
# Both set up .venv (and the system libraries the simulator needs) on first use.
VENV := .venv
STAMP := $(VENV)/.installed
export MUJOCO_GL ?= egl
export PYOPENGL_PLATFORM ?= egl

.PHONY: demo test test-fast setup s3-server clean

$(STAMP): pyproject.toml setup.py constraints.txt scripts/bootstrap.sh
	./scripts/bootstrap.sh

setup: $(STAMP)

demo: $(STAMP)
	$(VENV)/bin/tactic demo

test: $(STAMP) s3-server
	$(VENV)/bin/python -m pytest -q

# The S3 push/pull tests serve a real S3-compatible server (SeaweedFS) on loopback; its binary is built once
# with Go and cached outside the repo (~/.cache/tactic/weed).
s3-server:
	@./scripts/seaweedfs.sh >/dev/null

# Local loop: everything but the slow end-to-end tests.
test-fast: $(STAMP)
	$(VENV)/bin/python -m pytest -q -m "not slow"

clean:
	rm -rf $(VENV) outputs multirun .pytest_cache
