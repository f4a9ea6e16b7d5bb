"""The 40 Hz LeRobot dataset: build from raw sessions, dataset tools (info, validate, push, pull, viz).

Feature names live in :mod:`tactic_data.dataset.features`; what the builder keeps beside LeRobot's files
(episode metadata, sync reports) in :mod:`tactic_data.dataset.sidecar`.
"""
