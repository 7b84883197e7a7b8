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

# Source names of each joint (skeleton segments, joint-centre labels), first present wins: the
# C++ table (daemon/formats/joint_names.cpp), which tests/test_bridge.py keeps this equal to.
JOINT_ALIASES = {
    "r_shoulder": ("r_shoulder", "RightArm", "UpperArm_R", "RightUpperArm", "R_UpperArm", "RUArm", "RShldr", "RShoulder", "RightShoulder", "Shoulder_R", "RSJC"),
    "r_elbow": ("r_elbow", "RightForeArm", "LowerArm_R", "RightLowerArm", "R_Forearm", "RFArm", "RightElbow", "RElbow", "Elbow_R", "REJC"),
    "r_wrist": ("r_wrist", "RightHand", "Hand_R", "RightWrist", "RWrist", "R_Hand", "Wrist_R", "RWJC"),
    "l_shoulder": ("l_shoulder", "LeftArm", "UpperArm_L", "LeftUpperArm", "L_UpperArm", "LUArm", "LShldr", "LShoulder", "LeftShoulder", "Shoulder_L", "LSJC"),
    "l_elbow": ("l_elbow", "LeftForeArm", "LowerArm_L", "LeftLowerArm", "L_Forearm", "LFArm", "LeftElbow", "LElbow", "Elbow_L", "LEJC"),
    "l_wrist": ("l_wrist", "LeftHand", "Hand_L", "LeftWrist", "LWrist", "L_Hand", "Wrist_L", "LWJC"),
    "r_hip": ("r_hip", "RightUpLeg", "UpperLeg_R", "RightThigh", "RightHip", "RHip", "Thigh_R", "R_Thigh", "RHJC"),
    "r_knee": ("r_knee", "RightLeg", "LowerLeg_R", "RightShin", "RShin", "RightKnee", "RKnee", "R_Calf", "Knee_R", "RKJC"),
    "r_ankle": ("r_ankle", "RightFoot", "Foot_R", "RightAnkle", "RAnkle", "Ankle_R", "R_Foot", "RAJC"),
    "l_hip": ("l_hip", "LeftUpLeg", "UpperLeg_L", "LeftThigh", "LeftHip", "LHip", "Thigh_L", "L_Thigh", "LHJC"),
    "l_knee": ("l_knee", "LeftLeg", "LowerLeg_L", "LeftShin", "LShin", "LeftKnee", "LKnee", "L_Calf", "Knee_L", "LKJC"),
    "l_ankle": ("l_ankle", "LeftFoot", "Foot_L", "LeftAnkle", "LAnkle", "Ankle_L", "L_Foot", "LAJC"),
    "head": ("head", "HeadCenter", "Head_Center", "Nose"),
    "neck": ("neck", "LowerNeck", "Neck1"),
}


def normalise_joint_name(name: str) -> str:
    """As the C++ matcher: case, '_', '-', ' ', '.' and a "Subject:" prefix do not count."""
    name = name.rsplit(":", 1)[-1]
    return "".join(c for c in name.lower() if c not in "_- .")


def assign_joints(names: list, overrides: dict | None = None) -> dict:
    """Canonical joint -> index into `names` (absent joints left out). `overrides` (canonical ->
    source name) win over the aliases; an override naming no source is an error."""
    index = {}
    for i, n in enumerate(names):
        index.setdefault(normalise_joint_name(n), i)
    out = {}
    for joint, source in (overrides or {}).items():
        if joint not in JOINT_ALIASES:
            raise ValueError(f"--joints: '{joint}' is not a joint (one of {', '.join(JOINT_NAMES)})")
        i = index.get(normalise_joint_name(source))
        if i is None:
            raise ValueError(f"--joints {joint}={source}: no point '{source}' in the source (it has {', '.join(names[:12])}"
                             f"{' ...' if len(names) > 12 else ''})")
        out[joint] = i
    for joint, aliases in JOINT_ALIASES.items():
        if joint in out:
            continue
        for a in aliases:
            if (i := index.get(normalise_joint_name(a))) is not None:
                out[joint] = i
                break
    return out


# The Plug-in-Gait markers mvalignd computes joint centres from (daemon/formats/plugin_gait.cpp
# kRequired, which tests/test_bridge.py keeps this equal to), and LPSI + RPSI or SACR behind the
# pelvis: a bridge may send these alone.
PLUGIN_GAIT_MARKERS = ("LASI", "RASI", "LTHI", "RTHI", "LKNE", "RKNE", "LTIB", "RTIB", "LANK", "RANK", "LSHO", "RSHO",
                       "LELB", "RELB", "LWRA", "LWRB", "RWRA", "RWRB", "LFHD", "RFHD", "LBHD", "RBHD", "C7", "CLAV")


def has_plugin_gait_markers(names: list) -> bool:
    have = {normalise_joint_name(n) for n in names}
    if not all(normalise_joint_name(m) in have for m in PLUGIN_GAIT_MARKERS):
        return False
    return {"lpsi", "rpsi"} <= have or "sacr" in have
