"""Real recordings: reading trials, the sit-to-stand phases and repetitions, Figure 4, video against
motion capture."""
