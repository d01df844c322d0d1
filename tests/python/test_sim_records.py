# SPDX-License-Identifier: Apache-2.0
"""report.json ``projection`` records (runner.projection_key): the first and the last cast frame of
each goal, item and base, never a later frame filed as a base the item does not have."""

from __future__ import annotations

from bimproj_sim.runner import projection_key


def test_later_frames_of_a_one_base_item_are_its_last_frame_not_another_base() -> None:
    scored: dict[tuple[str, str], dict] = {}
    for seq in (10, 48, 270):  # three lit frames of goal g1, one base each
        scored[projection_key(scored, "g1", "S2", 0)] = {"seq": seq}
    assert scored == {("g1", "S2"): {"seq": 10}, ("g1", "S2@last"): {"seq": 270}}


def test_bases_of_one_item_keep_their_own_first_and_last() -> None:
    scored: dict[tuple[str, str], dict] = {}
    for seq in (1, 2, 3):
        for base in (0, 1):
            scored[projection_key(scored, "g", "L", base)] = {"seq": seq, "base": base}
    assert scored == {("g", "L"): {"seq": 1, "base": 0}, ("g", "L#1"): {"seq": 1, "base": 1},
                      ("g", "L@last"): {"seq": 3, "base": 0}, ("g", "L#1@last"): {"seq": 3, "base": 1}}
    assert projection_key(scored, "g2", "L", 0) == ("g2", "L")  # another goal: its own first frame
