"""The numbers a lesson's captions quote: each step evaluated at its posture and options, and each
placeholder (`{support:rect_fem_r}`, `{foot_position}`, `{support:soleus_r@2}`) filled in the units the
GUI shows."""

from __future__ import annotations

from explorer.dynamics.evaluation import evaluate
from explorer.teaching.lessons import FIELDS, PLACEHOLDER, Lesson


def evaluate_steps(model, lesson: Lesson) -> list:
    """One Result per step (a single posture each), the steps with the same options evaluated together."""
    out = [None] * len(lesson.steps)
    by_options = {}
    for k, s in enumerate(lesson.steps):
        by_options.setdefault(s.options, []).append(k)
    for opts, ks in by_options.items():
        res = evaluate(model, [lesson.steps[k].posture for k in ks], options=opts, paths=False)
        for j, k in enumerate(ks):
            out[k] = (res, j)
    return out


def value(model, results, field: str, muscle: str, step: int) -> float:
    """A placeholder's number in its display units (step 0-based)."""
    res, i = results[step]
    q = FIELDS[field]
    if q is None:
        return float(res.foot_position[i])
    return float(q.scale * q.of(res, model)[i, res.muscles.index(muscle)])


def captions(model, lesson: Lesson, digits: int = 3) -> list[str]:
    """Every step's caption with its placeholders replaced by the model's numbers."""
    from explorer.analyses.explain import format_number

    results = evaluate_steps(model, lesson)

    def fill(k):
        def sub(mt):
            f, muscle, at = mt.groups()
            v = value(model, results, f, muscle or "", int(at) - 1 if at else k)
            text = format_number(v, digits)
            return text if text.startswith("\u2212") or v == 0 else "+" + text
        return sub

    return [PLACEHOLDER.sub(fill(k), s.caption) for k, s in enumerate(lesson.steps)]
