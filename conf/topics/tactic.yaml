# Topics written by `tactic record` (TopicMap defaults).
defaults:
  - topics_schema
  - _self_

name: tactic
