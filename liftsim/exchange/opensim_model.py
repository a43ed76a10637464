"""The planar OpenSim model of a subject, built from the same scaled URDF liftsim solves on.

:func:`build_osim` reads the rendered ``human5`` URDF with yourdfpy (masses, centres
of mass, inertias, joint origins, axes and limits) and writes an OpenSim 4 model
file with xml.etree: the root link (both feet) is welded to ground; each revolute
URDF joint becomes a ``PinJoint`` whose coordinate has liftsim's joint name, its
URDF range [rad] and the same sign; each massless fixed frame (heel, toe, l5s1,
head, wrist, grip) becomes a marker, and so do the joint centres, with the names
:func:`~liftsim.exchange.axes.sample_frames` writes to .trc/.c3d files. The box is
a point mass welded at the grip (liftsim's payload model), so OpenSim's inverse
dynamics on this model and the exported motion gives liftsim's moments.

Bodies are expressed in OpenSim's axes (:data:`~liftsim.exchange.axes.TO_OPENSIM`):
the URDF's z (along each segment) is OpenSim's Y, so a cylinder visual keeps its
axis. Visuals are the URDF's ``simple`` shapes, so the file needs no mesh folder.
Gravity is liftsim's, 9.81 m/s^2, not OpenSim's default 9.80665.
"""

from __future__ import annotations

import io
import math
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Any

import numpy as np

from liftsim._validation import check_range
from liftsim.body.anthropometry import GRIP_ALONG_HAND
from liftsim.body.model import GRAVITY, render_urdf
from liftsim.errors import ModelError
from liftsim.exchange.axes import TO_OPENSIM

#: OpenSim's document version for 4.x model files.
OPENSIM_DOCUMENT_VERSION = "40000"
#: Radius of the sphere drawn at the grip for the box's point mass [m].
BOX_MARKER_RADIUS = 0.03
_SKIN = "0.87 0.72 0.60"
_BOX = "0.55 0.40 0.25"


def _vec(values: Any) -> str:
    return " ".join(repr(float(v)) for v in values)


def _sub(parent: ET.Element, tag: str, text: str | None = None, **attrib: str) -> ET.Element:
    element = ET.SubElement(parent, tag, attrib)
    if text is not None:
        element.text = text
    return element


def _offset_frame(parent: ET.Element, name: str, socket: str, translation: np.ndarray,
                  orientation: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> ET.Element:
    frame = _sub(parent, "PhysicalOffsetFrame", name=name)
    _sub(frame, "socket_parent", socket)
    _sub(frame, "translation", _vec(translation))
    _sub(frame, "orientation", _vec(orientation))
    return frame


def _geometry(frame: ET.Element, visual: Any, name: str, color: str) -> None:
    """Attach one URDF visual's shape (box, cylinder, sphere) to an offset frame."""
    holder = frame.find("attached_geometry")
    if holder is None:
        holder = _sub(frame, "attached_geometry")
    geometry = visual.geometry
    if geometry.box is not None:
        size = np.abs(TO_OPENSIM @ np.asarray(geometry.box.size, float))
        shape = _sub(holder, "Brick", name=name)
        _sub(shape, "socket_frame", "..")
        _add_appearance(shape, color)
        _sub(shape, "half_lengths", _vec(size / 2))
    elif geometry.cylinder is not None:  # URDF cylinders run along z = OpenSim's Y
        shape = _sub(holder, "Cylinder", name=name)
        _sub(shape, "socket_frame", "..")
        _add_appearance(shape, color)
        _sub(shape, "radius", repr(float(geometry.cylinder.radius)))
        _sub(shape, "half_height", repr(float(geometry.cylinder.length) / 2))
    elif geometry.sphere is not None:
        shape = _sub(holder, "Sphere", name=name)
        _sub(shape, "socket_frame", "..")
        _add_appearance(shape, color)
        _sub(shape, "radius", repr(float(geometry.sphere.radius)))


def _add_appearance(shape: ET.Element, color: str) -> None:
    appearance = _sub(shape, "Appearance")
    _sub(appearance, "color", color)


def _rotation(origin: np.ndarray, what: str) -> None:
    if not np.allclose(origin[:3, :3], np.eye(3), atol=1e-12):
        raise ModelError(f"{what} has a rotated origin (rpy != 0); the OpenSim export "
                         "supports only unrotated URDF joint origins")


def _body(bodyset: ET.Element, link: Any) -> None:
    body = _sub(bodyset, "Body", name=link.name)
    components = _sub(body, "components")
    for k, visual in enumerate(link.visuals):
        _rotation(visual.origin, f"visual {k} of link {link.name!r}")
        frame = _offset_frame(components, f"{link.name}_visual_{k}", "..",
                              TO_OPENSIM @ visual.origin[:3, 3])
        _geometry(frame, visual, f"{link.name}_shape_{k}", _SKIN)
    inertial = link.inertial
    rot = TO_OPENSIM @ inertial.origin[:3, :3]
    inertia = rot @ np.asarray(inertial.inertia, float) @ rot.T  # about the COM
    _sub(body, "mass", repr(float(inertial.mass)))
    _sub(body, "mass_center", _vec(TO_OPENSIM @ inertial.origin[:3, 3]))
    _sub(body, "inertia", _vec([inertia[0, 0], inertia[1, 1], inertia[2, 2],
                                inertia[0, 1], inertia[0, 2], inertia[1, 2]]))


def _pin_joint(jointset: ET.Element, joint: Any, parent_path: str, child_path: str) -> None:
    """A URDF revolute joint as a PinJoint (which turns about its frames' Z)."""
    _rotation(joint.origin, f"joint {joint.name!r}")
    axis = TO_OPENSIM @ np.asarray(joint.axis, float)
    axis = axis / np.linalg.norm(axis)
    if abs(abs(axis[2]) - 1.0) > 1e-12:
        raise ModelError(f"joint {joint.name!r} turns about {joint.axis.tolist()}, not the "
                         "sagittal normal; the planar OpenSim export needs +-y axes")
    # A half turn about X flips Z, so a PinJoint turns about -Z with the same sign.
    flip = (math.pi, 0.0, 0.0) if axis[2] < 0 else (0.0, 0.0, 0.0)
    pin = _sub(jointset, "PinJoint", name=joint.name)
    _sub(pin, "socket_parent_frame", f"{joint.parent}_offset")
    _sub(pin, "socket_child_frame", f"{joint.child}_offset")
    coordinates = _sub(pin, "coordinates")
    coordinate = _sub(coordinates, "Coordinate", name=joint.name)
    _sub(coordinate, "default_value", "0")
    _sub(coordinate, "default_speed_value", "0")
    _sub(coordinate, "range", _vec([joint.limit.lower, joint.limit.upper]))
    # Not clamped: a coordinate file outside the range is shown as it is.
    _sub(coordinate, "clamped", "false")
    _sub(coordinate, "locked", "false")
    frames = _sub(pin, "frames")
    _offset_frame(frames, f"{joint.parent}_offset", parent_path,
                  TO_OPENSIM @ joint.origin[:3, 3], flip)
    _offset_frame(frames, f"{joint.child}_offset", child_path, np.zeros(3), flip)


def _weld(jointset: ET.Element, name: str, parent_path: str, child_path: str,
          translation: np.ndarray) -> None:
    weld = _sub(jointset, "WeldJoint", name=name)
    parent_frame, child_frame = f"{name}_parent_offset", f"{name}_child_offset"
    _sub(weld, "socket_parent_frame", parent_frame)
    _sub(weld, "socket_child_frame", child_frame)
    frames = _sub(weld, "frames")
    _offset_frame(frames, parent_frame, parent_path, translation)
    _offset_frame(frames, child_frame, child_path, np.zeros(3))


def build_osim(height: float, mass: float, load: float = 0.0,
               name: str = "liftsim_human5",
               grip_along_hand: float = GRIP_ALONG_HAND) -> str:
    """The OpenSim model (.osim XML text) of a subject holding a box.

    Args:
        height: body height [m]
        mass: body mass [kg]
        load: box mass, a point mass welded at the grip; 0 for none [kg]
        name: the model's name
        grip_along_hand: the grip beyond the wrist [hand lengths]
            (``Task.grip_along_hand``)

    Returns:
        The model file's text (OpenSim 4.x format).

    Raises:
        ModelError: the URDF has a joint the planar export does not support.
    """
    import yourdfpy

    load = check_range("task.load", load, 0.0, 60.0, "kg")
    urdf = yourdfpy.URDF.load(io.StringIO(render_urdf(height, mass, "simple", grip_along_hand)),
                              build_scene_graph=False, load_meshes=False)
    robot = urdf.robot
    links = {link.name: link for link in robot.links}
    children = {joint.child for joint in robot.joints}
    roots = [n for n in links if n not in children]
    if len(roots) != 1:
        raise ModelError(f"the URDF needs exactly one root link, found {roots}")

    document = ET.Element("OpenSimDocument", Version=OPENSIM_DOCUMENT_VERSION)
    model = _sub(document, "Model", name=name)
    _sub(model, "credits", "liftsim: Winter-scaled sagittal 5-link body "
                           f"(height {height:g} m, mass {mass:g} kg, box {load:g} kg)")
    _sub(model, "publications", "Winter, Biomechanics and Motor Control of Human Movement, "
                                "4th ed. (2009), Table 4.1")
    _sub(model, "length_units", "meters")
    _sub(model, "force_units", "N")
    _sub(model, "gravity", _vec([0.0, -GRAVITY, 0.0]))
    _sub(model, "Ground", name="ground")
    bodyset = _sub(_sub(model, "BodySet", name="bodyset"), "objects")
    jointset = _sub(_sub(model, "JointSet", name="jointset"), "objects")
    markerset = _sub(_sub(model, "MarkerSet", name="markerset"), "objects")

    def marker(label: str, body: str, location: np.ndarray) -> None:
        element = _sub(markerset, "Marker", name=label)
        _sub(element, "socket_parent_frame", f"/bodyset/{body}")
        _sub(element, "location", _vec(location))
        _sub(element, "fixed", "false")

    grip: tuple[str, np.ndarray] | None = None
    massive = {n for n, link in links.items() if link.inertial is not None}
    for link in robot.links:
        if link.name in massive:
            _body(bodyset, link)
    _weld(jointset, f"{roots[0]}_weld", "/ground", f"/bodyset/{roots[0]}", np.zeros(3))
    for joint in robot.joints:
        parent_path, child_path = f"/bodyset/{joint.parent}", f"/bodyset/{joint.child}"
        if joint.type == "revolute":
            if joint.child not in massive:
                raise ModelError(f"joint {joint.name!r} moves the massless link {joint.child!r}")
            _pin_joint(jointset, joint, parent_path, child_path)
            marker(joint.name, joint.child, np.zeros(3))
        elif joint.type == "fixed" and joint.child not in massive:
            _rotation(joint.origin, f"joint {joint.name!r}")
            if joint.child == "grip":
                grip = (joint.parent, TO_OPENSIM @ joint.origin[:3, 3])
                marker("box_centre", joint.parent, grip[1])
            else:
                marker(joint.child, joint.parent, TO_OPENSIM @ joint.origin[:3, 3])
        else:
            raise ModelError(f"joint {joint.name!r} of type {joint.type!r} is not supported")
    if load > 0:
        if grip is None:
            raise ModelError("the URDF has no 'grip' frame to weld the box to")
        box = _sub(bodyset, "Body", name="box")
        components = _sub(box, "components")
        frame = _offset_frame(components, "box_visual", "..", np.zeros(3))
        holder = _sub(frame, "attached_geometry")
        sphere = _sub(holder, "Sphere", name="box_shape")
        _sub(sphere, "socket_frame", "..")
        _add_appearance(sphere, _BOX)
        _sub(sphere, "radius", repr(BOX_MARKER_RADIUS))
        _sub(box, "mass", repr(load))
        _sub(box, "mass_center", "0 0 0")
        _sub(box, "inertia", "0 0 0 0 0 0")  # liftsim's payload is a point mass
        _weld(jointset, "box_weld", f"/bodyset/{grip[0]}", "/bodyset/box", grip[1])
    ET.indent(document, space="  ")
    return '<?xml version="1.0" encoding="UTF-8" ?>\n' + ET.tostring(document, "unicode") + "\n"


def write_osim(path: str | Path, height: float, mass: float, load: float = 0.0,
               name: str = "liftsim_human5",
               grip_along_hand: float = GRIP_ALONG_HAND) -> Path:
    """Write :func:`build_osim`'s model to ``path``; returns the path."""
    path = Path(path)
    tmp = path.with_suffix(path.suffix + ".tmp")
    tmp.write_text(build_osim(height, mass, load, name, grip_along_hand))
    tmp.replace(path)
    return path
