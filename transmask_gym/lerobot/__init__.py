"""LeRobot datasets in and out: export a demonstration set, train on a recorded one.

- :func:`export_lerobot`, :class:`ExportSummary`, :func:`scene_fps` (:mod:`.export`): a
  :class:`~transmask_gym.data.DemoSet` written as a LeRobotDataset v3.0 directory.
- :func:`load_lerobot`, :class:`LeRobotSource` (:mod:`.dataset`): a LeRobotDataset v2.1 / v3.0
  directory read as a :class:`~transmask_gym.data.DemoSet`, for ``train_policy``.
- :func:`layout_from_yaml`, :func:`layout_from_mapping`, :func:`named_elements_layout`
  (:mod:`.layout_file`): the state layout of a dataset recorded elsewhere.
- :class:`LeRobotDatasetError`, :func:`require_pyarrow` and the on-disk names (:mod:`.format`).

Only pyarrow is needed (``pip install 'transmask-gym[lerobot]'``), imported when a dataset is
read or written; LeRobot itself is not (its pins conflict with ours): the format is the
interface. See ``docs/guide/lerobot.md``.
"""

from transmask_gym.lerobot.dataset import LeRobotSource, load_lerobot
from transmask_gym.lerobot.export import ExportSummary, export_lerobot, scene_fps
from transmask_gym.lerobot.format import LeRobotDatasetError, require_pyarrow
from transmask_gym.lerobot.layout_file import (
    layout_from_mapping,
    layout_from_yaml,
    named_elements_layout,
)

__all__ = [
    "ExportSummary",
    "LeRobotDatasetError",
    "LeRobotSource",
    "export_lerobot",
    "layout_from_mapping",
    "layout_from_yaml",
    "load_lerobot",
    "named_elements_layout",
    "require_pyarrow",
    "scene_fps",
]
