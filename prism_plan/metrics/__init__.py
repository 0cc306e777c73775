"""Metrics: episode summaries, world-model (Table 2) scores and paired differences."""
