"""Where a fit with a gear play starts: the play-free fit, then a screen of play widths against the spring.

A play makes a fit's cost rough: whether the carrier slips at a given moment, and so where the slider rests for the
rest of the test, changes with the constants in steps, and each step moves the rest of a time history. Around the
truth the cost is smooth (the same slips), but that basin is narrow, a few percent of the spring and a fraction of the
play wide, and a Sobol design over every bound seldom lands in it (a screen of 64 points, refined from the lowest 4,
found valleys at a spring of 1.1 and 1.4 for a truth of 2.2).

The play trades against the spring: in the play no torque passes, so a play-free model sees a softer spring on the
same data (the play-free fit of a 2.2 N m/rad spring with a 10 mrad play: 1.45). The screen therefore runs over the
two together: the play from none to its bound (geometric, as a play is known to a factor), the spring within
``factor`` of the play-free fit's, every other constant at the play-free fit's. The play-free fit makes up for the
play with the others too (on a 4 mm chirp, 7.5 times the gearbox damping), so in a second round each other constant
is screened alone at the best cell, and the cells again around the values found. The ``refine`` lowest cells of each
round are the starts of the joint fit; the calibration's agreement rule then says whether they met on one optimum.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from mrptmd.base.errors import InputError
from mrptmd.validation.numerics.calibration import Search, calibrate, screen_cost

PLAY = "gap_rad"
SPRING = "k_t"


@dataclass(frozen=True)
class PlayScreen:
    """How a fit with a play finds its starts (module docstring)."""

    gaps: int = 20  # play widths: none, and geometric from ``smallest_gap`` to the play's upper bound
    springs: int = 25  # spring stiffnesses, log-spaced within ``factor`` of the play-free fit's
    factor: float = 4.0
    refine: int = 3  # each round's lowest cells, each a start of the joint fit
    # Screens of the play against the spring; between two, each other constant is screened alone at the best cell,
    # over ``others_points`` values within ``others_factor`` of it (its whole range for a linear one).
    rounds: int = 2
    others_points: int = 21
    others_factor: float = 10.0
    smallest_gap: float = 1e-3  # rad: a play below a milliradian moves no response a rig resolves
    # The joint fit's relative difference step. The play's coordinate is linear, in radians, so the search's 1e-4 is an
    # absolute step of 1e-4 rad: wider than a chirp's whole band on a 10 mrad play (a few microradians), which stopped
    # starts in one valley at costs apart by several noise variances.
    diff_step: float = 1e-6

    def __post_init__(self):
        if self.gaps < 2 or self.springs < 1 or self.factor <= 1 or not 1 <= self.refine <= self.gaps * self.springs:
            raise InputError(f"play screen {self}: gaps >= 2, springs >= 1, factor > 1, 1 <= refine <= gaps * springs")
        if not (self.smallest_gap > 0 and self.diff_step > 0):
            raise InputError(
                f"play screen smallest_gap = {self.smallest_gap!r} rad, diff_step = {self.diff_step!r}: > 0"
            )


PLAY_SCREEN = PlayScreen()


@dataclass(frozen=True)
class PlayStarts:
    """The starts for the joint fit, and what found them (the report's record of the search)."""

    starts: tuple[np.ndarray, ...]
    play_free: np.ndarray  # the play-free fit's optimum, in the fit's coordinates (the play at 0)
    play_free_converged: bool
    cells: int  # in each screen of play against spring
    rounds: int  # screens of them
    evaluations: int


def play_starts(
    misfit: Callable[[np.ndarray], np.ndarray],
    names,
    low,
    high,
    start,
    scales,
    search: Search,
    screen: PlayScreen = PLAY_SCREEN,
    progress: Callable[[str], None] | None = None,
) -> PlayStarts:
    """Starts for a fit of ``names`` (one of them the play, in its own linear coordinate; the spring, if fitted, in
    its log; ``scales`` says each one's, "log" or "linear") by the play-free fit and the screens of play against
    spring (module docstring)."""
    names, scales = list(names), list(scales)
    low, high, start = (np.asarray(a, dtype=float) for a in (low, high, start))
    if PLAY not in names:
        raise InputError(f"a play screen needs the play ({PLAY}) among the fitted constants, not {names}")
    play = names.index(PLAY)
    others = [i for i in range(len(names)) if i != play]

    def with_play(x_others, gap):
        x = np.empty(len(names))
        x[others], x[play] = x_others, gap
        return x

    calls = 0
    x_free, free_converged = np.array([]), True
    if others:
        if progress:
            progress(f"a play: first the play-free fit of {', '.join(names[i] for i in others)}")
        found = calibrate(
            lambda y: misfit(with_play(y, 0.0)),
            low[others],
            high[others],
            [start[others]],
            max_evaluations=max(search.evaluations, len(others) + 1),
            diff_step=search.diff_step,
        )
        x_free, free_converged, calls = found.x, found.converged, found.evaluations
    gaps = np.concatenate([[0.0], np.geomspace(max(screen.smallest_gap, low[play]), high[play], screen.gaps - 1)])
    spring = others.index(names.index(SPRING)) if SPRING in names else None

    def cost(x) -> float:
        return screen_cost(misfit(x))

    def grid(around):
        """Every (play, spring) cell around ``around`` (the others' coordinates) and its cost."""
        springs = [math.nan]
        if spring is not None:
            offsets = np.linspace(-math.log(screen.factor), math.log(screen.factor), screen.springs)
            springs = np.clip(around[spring] + offsets, low[names.index(SPRING)], high[names.index(SPRING)])
        cells = []
        for gap in gaps:
            for value in springs:
                y = around.copy()
                if spring is not None:
                    y[spring] = value
                cells.append(with_play(y, gap))
        return cells, [cost(x) for x in cells]

    size = gaps.size * (screen.springs if spring is not None else 1)
    if progress:
        progress(f"a play: screening {size} cells of width x spring around the play-free fit")
    cells, costs = grid(x_free)
    calls += len(cells)
    # Each round's lowest cells are starts: the first round's found a chirp of 8 mm's valley where the second's
    # missed it, the second round's a chirp of 4 mm's, which the first missed.
    starts = [cells[k] for k in np.argsort(costs, kind="stable")[: screen.refine]]
    for _ in range(screen.rounds - 1):
        # The play-free fit made up for the play with the others too (a 4 mm chirp's: 7.5 times the gearbox damping),
        # so each is screened again at the best cell, and the cells around it after.
        best_cell = cells[int(np.argmin(costs))]
        best = best_cell[others]
        for j, i in enumerate(others):
            if j == spring:
                continue
            values = np.append(_axis(best[j], low[i], high[i], scales[i], screen), best[j])
            trials = []
            for value in values:
                y = best.copy()
                y[j] = value
                trials.append(cost(with_play(y, best_cell[play])))
            best[j] = values[int(np.argmin(trials))]
            calls += len(values)
        if progress:
            progress(f"a play: screening the {size} cells again around the others' best values")
        cells, costs = grid(best)
        calls += len(cells)
        starts += [cells[k] for k in np.argsort(costs, kind="stable")[: screen.refine]]
    unique = [x for k, x in enumerate(starts) if not any(np.array_equal(x, y) for y in starts[:k])]
    return PlayStarts(tuple(unique), with_play(x_free, 0.0), free_converged, len(cells), screen.rounds, calls)


def _axis(centre: float, low: float, high: float, scale: str, screen: PlayScreen) -> np.ndarray:
    """One other constant's screen: within ``screen.others_factor`` of ``centre`` for a log coordinate, the whole
    range for a linear one (an offset: none is a value it may want)."""
    if scale == "log":
        span = math.log(screen.others_factor)
        return np.clip(centre + np.linspace(-span, span, screen.others_points), low, high)
    return np.linspace(low, high, screen.others_points)
