"""AUROC against the informative elements: constant demo elements are marked and left out."""

from __future__ import annotations

import numpy as np
import pytest

from transmask_gym.data.collect import CollectConfig, collect_demonstrations
from transmask_gym.layout import StateLayout
from transmask_gym.masking import constant_elements, importance_auroc, informative_scores


@pytest.fixture(scope="module")
def demos():
    return collect_demonstrations(
        CollectConfig(scene="TransMask/metaworld-pick-place-v0", distractors=2, n_demos=3)
    )


def test_resting_distractor_elements_are_constant_and_only_those(demos) -> None:
    std = demos.observations().std(axis=0)
    constant = constant_elements(std)
    layout = demos.layout
    assert constant.any(), "a block no one touches keeps its height and quaternion"
    assert not (constant & layout.relevant_mask()).any()  # the robot, target and goal all move
    groups = {layout.element_groups()[i] for i in np.flatnonzero(constant)}
    assert groups <= {"distractor_0", "distractor_1"}


def test_constant_elements_leave_the_auroc_and_the_layout_alone(demos) -> None:
    layout = demos.layout
    relevant = layout.relevant_mask().copy()
    std = demos.observations().std(axis=0)
    constant = constant_elements(std)
    # A mask that ranks every relevant element above every informative irrelevant one, but
    # happens to leave weight on the constant columns (no gradient ever moves them).
    importance = np.where(relevant, 0.9, 0.1)
    importance[constant] = 1.0
    assert importance_auroc(importance, relevant) < 1.0
    scores = informative_scores(importance, layout, std)
    assert scores.auroc == 1.0 and scores.n_constant == int(constant.sum())
    assert set(scores.constant) == {layout.element_names()[i] for i in np.flatnonzero(constant)}
    assert scores.group_auroc == 1.0
    np.testing.assert_array_equal(layout.relevant_mask(), relevant)


def test_undefined_scores_say_why() -> None:
    layout = StateLayout.from_sizes([("robot", 2, True), ("block", 2, False)])
    scores = informative_scores(np.ones(4), layout, np.array([0.1, 0.1, 0.0, 0.0]))
    assert scores.auroc is None and "every state element is relevant" in scores.auroc_undefined
    assert scores.group_auroc is None and scores.n_constant == 2
    with pytest.raises(ValueError, match="shape"):
        informative_scores(np.ones(3), layout, np.ones(4))
