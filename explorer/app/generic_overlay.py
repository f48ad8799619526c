"""The Trial panel's overlay "the generic model of this model's family": the loaded trial's postures on
the generic model (analyses.subject.generic_result), drawn with the subject's own rises."""

from __future__ import annotations

from dataclasses import replace

from explorer.analyses.subject import generic_result

GENERIC = "generic"  # the overlay's value: this trial on the generic model, not another recording


class GenericOverlay:
    def __init__(self):
        self._key, self._value = None, (None, None)  # (trial, model, options) -> (GenericMatch, Result | None)

    def result(self, state):
        """The generic model's Result at the state's trial postures (None without a generic model), cached."""
        key = (id(state.trial), id(state.model), state.options)
        if self._key != key:
            self._key, self._value = key, generic_result(state.model, state.trial.postures, state.options)
        return self._value[1]

    def label(self, trial, reps, ores):
        """(the overlay's Trial under the generic model's name, its repetitions: the subject's, the note)."""
        match = self._value[0]
        if ores is None:
            return None, reps, f" No generic model to overlay: {match.reason}."
        return (replace(trial, name=f"generic {match.family}"), reps,
                f" Dashed: the generic model **{match.family}** at the same postures and rises.")
