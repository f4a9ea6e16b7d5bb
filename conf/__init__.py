"""Hydra configs of every stage (installed as the package ``tactic_conf``; see tactic_data/stage.py)."""
