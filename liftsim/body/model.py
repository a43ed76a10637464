"""The human model: the xacro rendered to URDF, loaded into Pinocchio, cached.

The URDF is rendered with xacrodoc, without ROS: ``package://example-robot-data``
mesh paths resolve to the share folder the ``example-robot-data`` wheel installs.
A rendered URDF is kept in the cache folder (:mod:`liftsim.body.rendered`), so
a new process does not render it again.
"""

from __future__ import annotations

import functools
import importlib.resources
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from liftsim._validation import check_range
from liftsim.body.anthropometry import GRIP_ALONG_HAND
from liftsim.body.rendered import cached_render
from liftsim.errors import InputError, ModelError

#: Joint names, root to tip; the order of every q, v, a and moment vector.
JOINT_NAMES: tuple[str, ...] = ("ankle", "knee", "hip", "shoulder", "elbow")

#: Segment (link) names carried by the joints above, in the same order.
SEGMENT_NAMES: tuple[str, ...] = ("shank", "thigh", "trunk", "upper_arm", "forearm")

#: Named points of the body. The joint names are Pinocchio joint frames (the
#: joint centres); the others are fixed frames of the URDF.
POINT_NAMES: tuple[str, ...] = (
    "heel",
    "toe",
    "ankle",
    "knee",
    "hip",
    "l5s1",
    "shoulder",
    "head",
    "elbow",
    "wrist",
    "grip",
)
#: Column of each point in the ``points`` output of the dynamics.
POINT_INDEX: dict[str, int] = {name: k for k, name in enumerate(POINT_NAMES)}

#: Standard gravity [m/s^2].
GRAVITY = 9.81

#: Accepted anthropometry; Winter's proportions are for adults.
HEIGHT_RANGE = (1.0, 2.3)
MASS_RANGE = (20.0, 250.0)
#: Where the grip may lie beyond the wrist [hand lengths]: from the wrist to a
#: hand length past the fingertips.
GRIP_RANGE = (0.0, 2.0)
VISUALS = ("mesh", "simple")


def xacro_path() -> Path:
    """Return the path of ``human5.urdf.xacro``, installed as package data ``liftsim.models``."""
    # A wheel installs it as a real file, so the traversable is a filesystem path
    # that xacrodoc can read.
    path = Path(str(importlib.resources.files("liftsim.models") / "human5.urdf.xacro"))
    if not path.is_file():
        raise ModelError(f"human5.urdf.xacro not found at {path}; reinstall liftsim")
    return path


def example_robot_data_share() -> Path:
    """Return the share folder of the ``example-robot-data`` wheel (holds ``robots/``)."""
    import importlib.metadata  # 60 ms, needed only when a URDF is rendered

    try:
        dist = importlib.metadata.distribution("example-robot-data")
    except importlib.metadata.PackageNotFoundError as exc:
        raise ModelError("example-robot-data is missing: pip install example-robot-data") from exc
    share = Path(str(dist.locate_file("cmeel.prefix/share/example-robot-data")))
    if not (share / "robots").is_dir():
        raise ModelError(f"example-robot-data share folder not found at {share}")
    return share


@functools.lru_cache(maxsize=64)
def render_urdf(height: float, mass: float, visual: str = "mesh",
                grip_along_hand: float = GRIP_ALONG_HAND) -> str:
    """Render the xacro for one subject; cached by its arguments, here and on disk.

    Args:
        height: body height [m]
        mass: body mass [kg]
        visual: ``"mesh"`` for example-robot-data meshes, ``"simple"`` for shapes
        grip_along_hand: where the grip (the box centre) lies beyond the wrist,
            along the forearm [hand lengths] (``Task.grip_along_hand``)

    Returns:
        The URDF text, with mesh paths as absolute ``file://`` URIs.
    """
    height = check_range("subject.height", height, *HEIGHT_RANGE, "m")
    mass = check_range("subject.mass", mass, *MASS_RANGE, "kg")
    grip_along_hand = check_range("task.grip_along_hand", grip_along_hand, *GRIP_RANGE,
                                  "hand lengths")
    if visual not in VISUALS:
        raise InputError("visual", visual, f"one of {VISUALS}")
    arguments = {"height": repr(height), "mass": repr(mass), "visual": visual,
                 "grip_along_hand": repr(grip_along_hand)}
    return cached_render(xacro_path(), arguments, lambda: _render(arguments))


def _render(arguments: dict[str, str]) -> str:
    import xacrodoc

    if arguments["visual"] == "mesh":
        xacrodoc.packages.update_package_cache(
            {"example-robot-data": str(example_robot_data_share())})
    doc = xacrodoc.XacroDoc.from_file(str(xacro_path()), subargs=arguments, walk_up=False)
    return doc.to_urdf_string()


@dataclass(frozen=True, eq=False)
class HumanModel:
    """A subject's Pinocchio model with the names and indices liftsim uses.

    Attributes:
        height: body height [m]
        mass: body mass [kg]
        urdf: the rendered URDF text
        model: the Pinocchio model (fixed base at the feet)
        grip_along_hand: the grip's place beyond the wrist [hand lengths]
    """

    height: float
    mass: float
    urdf: str
    model: object
    grip_along_hand: float = GRIP_ALONG_HAND

    @property
    def nq(self) -> int:
        """Number of joint coordinates (5)."""
        return int(self.model.nq)

    def frame_id(self, name: str) -> int:
        """Return the Pinocchio frame index of a named point."""
        if not self.model.existFrame(name):
            raise ModelError(f"frame {name!r} is not in the model; known: {POINT_NAMES}")
        return int(self.model.getFrameId(name))

    @property
    def lower_limits(self) -> np.ndarray:
        """Joint lower limits from the URDF [rad]."""
        return np.array(self.model.lowerPositionLimit)

    @property
    def upper_limits(self) -> np.ndarray:
        """Joint upper limits from the URDF [rad]."""
        return np.array(self.model.upperPositionLimit)

    @property
    def velocity_limits(self) -> np.ndarray:
        """Joint velocity limits from the URDF [rad/s]."""
        return np.array(self.model.velocityLimit)

    def visual_model(self) -> object:
        """The visual geometry (meshes or shapes) as a Pinocchio GeometryModel; read it only.

        Loaded once per model: parsing the meshes takes about 0.9 s, and a
        playback page asked for it twice (the workbench once per re-solve).
        """
        cached = self.__dict__.get("_visual")
        if cached is None:
            import pinocchio as pin

            cached = pin.buildGeomFromUrdfString(self.model, self.urdf, pin.GeometryType.VISUAL)
            object.__setattr__(self, "_visual", cached)  # a cache, not state: frozen otherwise
        return cached


def load_model(height: float, mass: float, visual: str = "mesh",
               grip_along_hand: float = GRIP_ALONG_HAND) -> HumanModel:
    """Render and load the human model for a subject; cached by its arguments.

    Args:
        height: body height [m]
        mass: body mass [kg]
        visual: ``"mesh"`` or ``"simple"``, only affects the visual geometry
        grip_along_hand: where the grip (the box centre, where the load acts)
            lies beyond the wrist, along the forearm [hand lengths]; a property
            of how the task's box is held (``Task.grip_along_hand``). Its
            place is one of the model's numbers, so it needs no new kernels.
    """
    height = check_range("subject.height", height, *HEIGHT_RANGE, "m")
    mass = check_range("subject.mass", mass, *MASS_RANGE, "kg")
    grip_along_hand = check_range("task.grip_along_hand", grip_along_hand, *GRIP_RANGE,
                                  "hand lengths")
    # One cache entry however the arguments were passed (by position or by name).
    return _load_model(float(height), float(mass), visual, float(grip_along_hand))


@functools.lru_cache(maxsize=64)
def _load_model(height: float, mass: float, visual: str, grip_along_hand: float) -> HumanModel:
    import pinocchio as pin

    urdf = render_urdf(height, mass, visual, grip_along_hand)
    model = pin.buildModelFromXML(urdf)
    if tuple(model.names[1:]) != JOINT_NAMES:
        raise ModelError(f"unexpected joints {tuple(model.names[1:])}, expected {JOINT_NAMES}")
    return HumanModel(height=height, mass=mass, urdf=urdf, model=model,
                      grip_along_hand=float(grip_along_hand))


def model_for(subject: object, task: object, visual: str = "mesh") -> HumanModel:
    """The model of a subject holding a task's box: :func:`load_model` of both.

    Args:
        subject: a :class:`~liftsim.subject.Subject` (height, mass)
        task: a :class:`~liftsim.task.Task` (``grip_along_hand``)
        visual: see :func:`load_model`
    """
    return load_model(subject.height, subject.mass, visual, task.grip_along_hand)
