"""`tactic record`: the teleoperation loop over configured sources, writing one raw MCAP per episode.

See :mod:`tactic_data.record.loop` for the tick, :mod:`tactic_data.record.sources` for the backends.
"""
