"""A class's results: every question the presenter asked, each student's pick under the anonymous label
that student's tab chose, the model's answer and whether the pick was right; as a CSV for the
presenter, and the share right per question. Pure: the hub keeps the asked polls (in the presenter's
session only, gone with it); nothing here names a student beyond that label.
"""

from __future__ import annotations

import csv
import io
import re
import secrets
from dataclasses import dataclass

from explorer.teaching.lessons import POSTURE_KEYS

COLUMNS = ("question_no", "question", "quantity", *POSTURE_KEYS, "student", "pick", "model_answer", "right")
LABEL_ALPHABET = "ABCDEFGHJKLMNPQRSTUVWXYZ23456789"
MAX_LABEL = 24


def new_label() -> str:
    """An anonymous label a tab starts with (e.g. "student-K7QX")."""
    return "student-" + "".join(secrets.choice(LABEL_ALPHABET) for _ in range(4))


def clean_label(label) -> str:
    """A label as kept: one line of letters, digits, spaces and -_. at most MAX_LABEL long ("" if none)."""
    return re.sub(r"[^\w .\-]", "", str(label or ""))[:MAX_LABEL].strip(" .-")


@dataclass(frozen=True)
class Share:
    number: int  # 1-based, in the order asked
    question: str
    right: int
    picks: int
    answer: str | None  # the model's answer (None if it is not known)

    @property
    def fraction(self) -> float | None:
        return self.right / self.picks if self.picks else None


def answer_of(poll) -> str | None:
    """The model's answer of a poll: the revealed one, else the one computed when it was asked."""
    r = poll.revealed
    return r.answer if r is not None else getattr(poll, "expected", None)


def shares(polls) -> list[Share]:
    out = []
    for k, p in enumerate(polls, 1):
        picks, ans = p.picks(), answer_of(p)
        out.append(Share(k, p.question, sum(m == ans for _, m in picks) if ans else 0, len(picks), ans))
    return out


def rows(polls) -> list[dict]:
    """One row per pick (a question nobody answered: one row without a student)."""
    out = []
    for k, p in enumerate(polls, 1):
        ans = answer_of(p)
        posture = p.posture if p.posture is not None else (None,) * len(POSTURE_KEYS)
        head = {"question_no": k, "question": p.question, "quantity": p.quantity,
                **{key: ("" if v is None else f"{float(v):g}") for key, v in zip(POSTURE_KEYS, posture)}}
        picks = p.picks() or ((None, None),)
        for label, muscle in picks:
            out.append({**head, "student": label or "", "pick": muscle or "", "model_answer": ans or "",
                        "right": "" if muscle is None or ans is None else ("right" if muscle == ans else "wrong")})
    return out


def _cell(v) -> str:
    """A cell a spreadsheet shows as text (never runs it as a formula)."""
    s = str(v)
    return "'" + s if s[:1] in ("=", "+", "-", "@") and not _number(s) else s


def _number(s: str) -> bool:
    try:
        float(s)
        return True
    except ValueError:
        return False


def to_csv(polls) -> str:
    buf = io.StringIO()
    w = csv.DictWriter(buf, COLUMNS, lineterminator="\n")
    w.writeheader()
    for r in rows(polls):
        w.writerow({k: _cell(v) for k, v in r.items()})
    return buf.getvalue()


def shares_markdown(polls) -> str:
    """Per question, the share of the class that picked the model's answer (for the presenter)."""
    sh = shares(polls)
    if not sh:
        return "No questions asked yet."
    lines = ["| # | question | answer | right |", "|---:|---|---|---:|"]
    for s in sh:
        share = "no picks" if s.fraction is None else f"{s.right} of {s.picks} ({100 * s.fraction:.0f} %)"
        lines.append(f"| {s.number} | {s.question[:60]} | {s.answer or '?'} | {share} |")
    return "\n".join(lines)
