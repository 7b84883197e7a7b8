"""The canonical joint set, in wire order (proto/mvalign.fbs JointId)."""

JOINT_NAMES = (
    "r_shoulder", "r_elbow", "r_wrist", "l_shoulder", "l_elbow", "l_wrist",
    "r_hip", "r_knee", "r_ankle", "l_hip", "l_knee", "l_ankle",
    "head", "neck",
)
JOINT_COUNT = len(JOINT_NAMES)

# Pairs of joint indices for drawing the skeleton.
BONES = tuple(
    (JOINT_NAMES.index(a), JOINT_NAMES.index(b))
    for a, b in (
        ("head", "neck"), ("neck", "r_shoulder"), ("r_shoulder", "r_elbow"), ("r_elbow", "r_wrist"),
        ("neck", "l_shoulder"), ("l_shoulder", "l_elbow"), ("l_elbow", "l_wrist"),
        ("r_hip", "r_knee"), ("r_knee", "r_ankle"), ("l_hip", "l_knee"), ("l_knee", "l_ankle"),
        ("r_hip", "l_hip"), ("r_shoulder", "l_shoulder"), ("r_shoulder", "r_hip"), ("l_shoulder", "l_hip"),
    )
)
