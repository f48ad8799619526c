"""Teaching IAA: lessons, the classroom hub (presenter and followers), predict-then-reveal."""
