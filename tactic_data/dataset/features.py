"""The dataset's feature names and specs (DESIGN.md §6): the contract between record/build, label, train
and deploy. Import the names from here rather than spelling them."""

from __future__ import annotations

from tactic_data.robot import TAXELS, gen3

RGB = "observation.images.rgb"
DEPTH = "observation.images.depth"
STATE = "observation.state"
VELOCITY = "observation.velocity"
TACTILE = "observation.tactile"
EXO = "observation.exo"
ACTION = "action"
# Added by labelling (issue 6), listed here so every stage spells them the same way.
PROXIMITY = "observation.images.proximity"
PROGRESS = "observation.progress"

VIDEO_KEYS = (RGB, DEPTH)
VECTOR_KEYS = (STATE, VELOCITY, TACTILE, EXO, ACTION)
FPS = 40
ROBOT_TYPE = "kinova_gen3_tactile_skin"

JOINT_NAMES = list(gen3.JOINT_NAMES)
PAD_NAMES = [t.name for t in TAXELS]


def dataset_features(width: int, height: int) -> dict[str, dict]:
    """LeRobot feature dict of a TACTIC dataset with images of ``width`` × ``height``."""
    img_names = ["height", "width", "channels"]
    return {
        RGB: {"dtype": "video", "shape": (height, width, 3), "names": img_names},
        DEPTH: {"dtype": "video", "shape": (height, width, 1), "names": img_names, "info": {"is_depth_map": True}},
        STATE: {"dtype": "float32", "shape": (len(JOINT_NAMES),), "names": JOINT_NAMES},  # q, rad
        VELOCITY: {"dtype": "float32", "shape": (len(JOINT_NAMES),), "names": JOINT_NAMES},  # dq, rad/s
        TACTILE: {"dtype": "float32", "shape": (len(PAD_NAMES),), "names": PAD_NAMES},  # pad forces, N
        EXO: {"dtype": "float32", "shape": (len(JOINT_NAMES),), "names": JOINT_NAMES},  # leader arm, rad
        ACTION: {"dtype": "float32", "shape": (len(JOINT_NAMES),), "names": JOINT_NAMES},  # commanded dq, rad/s
    }
