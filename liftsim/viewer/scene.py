"""The meshcat scene of one or more lifts: body meshes, box, table, floor, animation.

Every object lives under the scene path ``liftsim``, whose transform moves the
middle of the scene to the origin: meshcat's camera orbits the origin, so this
keeps the lift in the middle of the view while it is turned.
"""

from __future__ import annotations

import functools
import html
from pathlib import Path
from typing import Any

import numpy as np

from liftsim.body.model import model_for
from liftsim.body.outline import (
    CAPSULE_ENDS,
    CAPSULE_RADIUS,
    HEAD_CENTRE_OFFSET,
    HEAD_RADIUS,
    OBSTACLES,
)
from liftsim.solution import Solution

LAYOUTS = ("side", "overlay")
#: Body colours per solution (RGB in [0, 1]); the first is the URDF's skin colour.
BODY_COLORS = ((0.87, 0.72, 0.60), (0.45, 0.62, 0.88), (0.52, 0.78, 0.45), (0.88, 0.52, 0.55))
BOX_COLOR, TABLE_COLOR, FLOOR_COLOR = 0xB07D45, 0x646C78, 0xC8CCD0
SIDE_GAP = 0.4  # free floor between lifts shown side by side [m]
TABLE_DEPTH, TABLE_WIDTH, TABLE_LEG = 0.6, 1.0, 0.04  # not in the Task: drawing only [m]
OVERLAY_OPACITY = 0.55
#: What the drawn box leaves between its side faces and the palms [m]: touching,
#: without the two surfaces flickering through each other.
HAND_GAP = 0.002
#: The obstacle outline drawn over the body: a faint glass, so the meshes show through.
OUTLINE_COLOR, OUTLINE_OPACITY = 0x3A7BD5, 0.22


def frame_times(duration: float, fps: float) -> np.ndarray:
    """Animation instants from 0 to ``duration`` at ``fps``, the last one exactly at the end [s]."""
    t = np.arange(0.0, duration, 1.0 / fps)
    return np.append(t[t < duration - 1e-9], duration)


@functools.lru_cache(maxsize=64)
def _stl(path: str, scale: tuple[float, float, float]) -> tuple[np.ndarray, np.ndarray]:
    """Vertices [m] (scale applied, shared corners merged) and triangles of a binary STL."""
    raw = Path(path).read_bytes()
    count = int(np.frombuffer(raw[80:84], np.uint32)[0])
    if len(raw) != 84 + 50 * count:  # an ASCII STL: let trimesh read it
        import trimesh

        mesh = trimesh.load(path, force="mesh")
        return np.asarray(mesh.vertices) * scale, np.asarray(mesh.faces)
    rec = np.frombuffer(raw[84:], np.dtype([("n", "<f4", 3), ("v", "<f4", (3, 3)), ("a", "<u2")]))
    # Merging the repeated corners makes the file ~3x smaller and lets three.js
    # compute smooth vertex normals.
    vertices, faces = np.unique(rec["v"].reshape(-1, 3), axis=0, return_inverse=True)
    return vertices * np.asarray(scale), faces.reshape(-1, 3)


def _geometry(obj: Any) -> tuple[Any, np.ndarray]:
    """The meshcat geometry of a Pinocchio GeometryObject, and the extra transform it needs."""
    import meshcat.geometry as g

    shape = type(obj.geometry).__name__
    extra = np.eye(4)
    if obj.meshPath and Path(obj.meshPath).is_file():
        v, f = _stl(obj.meshPath, tuple(float(s) for s in obj.meshScale))
        return g.TriangularMeshGeometry(v, f), extra
    if shape == "Box":
        return g.Box(2 * np.asarray(obj.geometry.halfSide)), extra
    if shape == "Sphere":
        return g.Sphere(float(obj.geometry.radius)), extra
    if shape == "Cylinder":  # meshcat's cylinder runs along y, the URDF's along z
        extra[:3, :3] = [[1, 0, 0], [0, 0, -1], [0, 1, 0]]
        return g.Cylinder(2 * float(obj.geometry.halfLength), float(obj.geometry.radius)), extra
    raise ValueError(f"cannot draw visual {obj.name!r} of type {shape}")


def _material(rgb: tuple[float, float, float] | int, opacity: float = 1.0) -> Any:
    import meshcat.geometry as g

    if not isinstance(rgb, int):
        r, g_, b = (int(round(c * 255)) for c in rgb)
        rgb = r << 16 | g_ << 8 | b
    return g.MeshPhongMaterial(color=rgb, opacity=opacity, reflectivity=0.3)


def _translation(p: Any) -> np.ndarray:
    out = np.eye(4)
    out[:3, 3] = p
    return out


def _draw_static(vis: Any, sol: Solution, k: int, offset: np.ndarray, opacity: float) -> None:
    """Table and box path of one lift, under ``liftsim/lift<k>``."""
    import meshcat.geometry as g

    root = vis[f"liftsim/lift{k}"]
    root.set_transform(_translation(offset))
    table = sol.task.table
    if table is not None:
        top, front = table.top_height, table.front_edge_x
        slab = table.thickness if table.open_below else top  # closed below: solid to the floor
        root["table/top"].set_object(g.Box([TABLE_DEPTH, TABLE_WIDTH, slab]),
                                     _material(TABLE_COLOR, opacity))
        root["table/top"].set_transform(_translation([front + TABLE_DEPTH / 2, 0, top - slab / 2]))
        if table.open_below:
            leg_height = top - table.thickness
            for j, (dx, dy) in enumerate([(0, -1), (0, 1), (1, -1), (1, 1)]):
                x = front + TABLE_LEG / 2 + dx * (TABLE_DEPTH - TABLE_LEG)
                y = dy * (TABLE_WIDTH - TABLE_LEG) / 2
                root[f"table/leg{j}"].set_object(g.Box([TABLE_LEG, TABLE_LEG, leg_height]),
                                                 _material(TABLE_COLOR, opacity))
                root[f"table/leg{j}"].set_transform(_translation([x, y, leg_height / 2]))
    path = sol.dense(4)["box_center"]
    points = np.vstack([path[:, 0], np.zeros(len(path)), path[:, 1]]).astype(np.float32)
    color = _material(BODY_COLORS[k % len(BODY_COLORS)]).color
    root["box_path"].set_object(g.Line(g.PointsGeometry(points), g.LineBasicMaterial(color=color)))


def _y_to(direction: np.ndarray) -> np.ndarray:
    """Rotation (3x3) that turns the y axis (meshcat's cylinder axis) onto ``direction``."""
    u = direction / np.linalg.norm(direction)
    y = np.array([0.0, 1.0, 0.0])
    v, c = np.cross(y, u), float(np.dot(y, u))
    if np.linalg.norm(v) < 1e-12:
        return np.eye(3) if c > 0 else np.diag([1.0, -1.0, -1.0])
    vx = np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])
    return np.eye(3) + vx + vx @ vx / (1.0 + c)


def _draw_outline(vis: Any, sol: Solution, k: int, human: Any, opacity: float) -> None:
    """The obstacles the box must not enter (liftsim.body.outline), on the joint frames.

    The head sphere and the trunk, thigh and shin capsules (a cylinder and two
    spheres each) are children of the joint frames, so they move with the body.
    """
    import meshcat.geometry as g

    model, height = human.model, sol.subject.height
    names = list(model.names)
    material = _material(OUTLINE_COLOR, OUTLINE_OPACITY * opacity)
    for name in OBSTACLES[1:]:
        # The capsule hangs on its first end's joint frame, in which the second
        # joint's placement is the far end.
        first, second = CAPSULE_ENDS[name]
        end = np.asarray(model.jointPlacements[names.index(second)].translation, dtype=float)
        radius = CAPSULE_RADIUS[name] * height
        node = vis[f"liftsim/lift{k}/body/{first}/outline/{name}"]
        node["core"].set_object(g.Cylinder(float(np.linalg.norm(end)), radius), material)
        pose = _translation(end / 2)
        pose[:3, :3] = _y_to(end)
        node["core"].set_transform(pose)
        for tip, at in (("a", np.zeros(3)), ("b", end)):
            node[tip].set_object(g.Sphere(radius), material)
            node[tip].set_transform(_translation(at))
    head = model.frames[human.frame_id("head")]
    top = np.asarray(head.placement.translation, dtype=float)
    centre = top - HEAD_CENTRE_OFFSET * height * top / np.linalg.norm(top)
    node = vis[f"liftsim/lift{k}/body/{names[head.parentJoint]}/outline/head"]
    node.set_object(g.Sphere(HEAD_RADIUS * height), material)
    node.set_transform(_translation(centre))


def _draw_body(vis: Any, sol: Solution, k: int, opacity: float) -> Any:
    """Body meshes and box of one lift; returns the subject's HumanModel."""
    import meshcat.geometry as g

    human = model_for(sol.subject, sol.task)
    rgb = BODY_COLORS[k % len(BODY_COLORS)]
    for obj in human.visual_model().geometryObjects:
        geometry, extra = _geometry(obj)
        node = vis[f"liftsim/lift{k}/body/{human.model.names[obj.parentJoint]}/{obj.name}"]
        color = rgb if k else tuple(float(c) for c in obj.meshColor[:3])
        node.set_object(geometry, _material(color, opacity))
        node.set_transform(obj.placement.homogeneous @ extra)
    box = g.Box([sol.task.box_width, _between_hands(human), sol.task.box_height])
    vis[f"liftsim/lift{k}/box"].set_object(box, _material(BOX_COLOR, opacity))
    return human


def _between_hands(human: Any) -> float:
    """The box's drawn depth: the gap between the forearm and hand meshes [m].

    The sagittal model holds the box at its centre; drawn, the hands press its
    side faces. A fixed fraction of stature made the box 2.5 cm deeper on each
    side than the gap, so the hands sank into it (issue 21).
    """
    elbow = human.model.getJointId("elbow")
    inner = []
    for obj in human.visual_model().geometryObjects:
        if obj.parentJoint != elbow or not (obj.meshPath and Path(obj.meshPath).is_file()):
            continue
        v, _ = _stl(obj.meshPath, tuple(float(s) for s in obj.meshScale))
        lateral = (v @ obj.placement.rotation.T + obj.placement.translation)[:, 1]
        inner.append(float(np.min(np.abs(lateral))))
    if not inner:  # no arm meshes (a primitive visual): about the shoulders' width
        return max(0.2, 0.259 * human.height - 0.05)
    return 2 * min(inner) - HAND_GAP


def _animate(vis: Any, sols: list[Solution], fps: float, loop: bool) -> None:
    """One meshcat animation for every lift: joint frames and box at ``fps``, real time."""
    import meshcat.animation as ma
    import pinocchio as pin

    anim = ma.Animation(default_framerate=fps)
    for k, sol in enumerate(sols):
        human = model_for(sol.subject, sol.task)
        data = human.model.createData()
        t = frame_times(float(sol.time[-1]), fps)
        s = sol.sample(t)
        for ti, q, box in zip(t, s["q"], s["box_center"], strict=True):
            pin.forwardKinematics(human.model, data, q)
            # Fractional frame numbers put the last key exactly at the lift time.
            with anim.at_frame(vis, ti * fps) as frame:
                for j in range(1, human.model.njoints):
                    frame[f"liftsim/lift{k}/body/{human.model.names[j]}"].set_transform(
                        data.oMi[j].homogeneous)
                frame[f"liftsim/lift{k}/box"].set_transform(_translation([box[0], 0.0, box[1]]))
    vis.set_animation(anim, play=True, repetitions=10_000 if loop else 1)


def _extent(sol: Solution) -> tuple[np.ndarray, np.ndarray]:
    """Lower and upper corners of what is drawn for one lift [m]."""
    pts = sol.dense(2)["points"]  # (3, n, points)
    x_hi = pts[0].max() + sol.task.box_width / 2
    if sol.task.table is not None:
        x_hi = max(x_hi, sol.task.table.front_edge_x + TABLE_DEPTH)
    z_hi = max(pts[2].max(), sol.subject.height, sol.task.table.top_height if sol.task.table else 0)
    return np.array([pts[0].min() - 0.05, -TABLE_WIDTH / 2, 0.0]), np.array([x_hi, TABLE_WIDTH / 2,
                                                                               z_hi])


def build_scene(vis: Any, sols: list[Solution], layout: str, fps: float, loop: bool,
                outline: bool = True) -> None:
    """Draw lifts, aim the camera at them, and load their animation.

    Args:
        vis: a meshcat Visualizer
        sols: the lifts
        layout: ``"side"`` or ``"overlay"``
        fps: animation frame rate [1/s]
        loop: repeat the animation
        outline: draw the head sphere and body capsules the box must not enter
    """
    import meshcat.geometry as g

    boxes = [_extent(s) for s in sols]
    # Side by side means one after the other along x, so that the camera, looking
    # at the sagittal plane from the subject's right, sees every lift unobstructed.
    spacing = max(hi[0] - lo[0] for lo, hi in boxes) + SIDE_GAP
    offsets = [np.array([spacing * k if layout == "side" else 0.0, 0.0, 0.0])
               for k in range(len(sols))]
    for k, (sol, off) in enumerate(zip(sols, offsets, strict=True)):
        opacity = OVERLAY_OPACITY if layout == "overlay" and k else 1.0
        if k == 0 or layout == "side":
            _draw_static(vis, sol, k, off, opacity)
        else:
            vis[f"liftsim/lift{k}"].set_transform(_translation(off))
        human = _draw_body(vis, sol, k, opacity)
        if outline:
            _draw_outline(vis, sol, k, human, opacity)
    lo = np.min([b[0] + off for b, off in zip(boxes, offsets, strict=True)], axis=0)
    hi = np.max([b[1] + off for b, off in zip(boxes, offsets, strict=True)], axis=0)
    size = hi - lo + [0.6, 0.6, 0.0]
    vis["liftsim/floor"].set_object(g.Box([size[0], size[1], 0.01]), _material(FLOOR_COLOR))
    vis["liftsim/floor"].set_transform(_translation([(lo[0] + hi[0]) / 2, 0.0, -0.005]))
    center = (lo + hi) / 2
    vis["liftsim"].set_transform(_translation(-center))
    vis["/Grid"].set_property("visible", False)  # it would cut the body at mid height
    vis["/Axes"].set_property("visible", False)
    # The renderer is transparent: the page's own background shows (plain, light).
    vis["/Background"].set_property("visible", False)
    # From the subject's right, a little in front and above, far enough to see it all.
    direction = np.array([0.3, -1.0, 0.3])
    distance = max(2.0, 0.75 * (hi[0] - lo[0]) + 0.4, 1.1 * (hi[2] - lo[2]))
    eye = direction / np.linalg.norm(direction) * distance
    # meshcat's camera sits in a frame turned +90 deg about x: (x, y, z)_world = (a, -c, b).
    vis["/Cameras/default/rotated/<object>"].set_property("position",
                                                          [eye[0], eye[2], -eye[1]])
    _animate(vis, sols, fps, loop)


def legend(sols: list[Solution], labels: list[str], title: str) -> str:
    """HTML overlay for the offline page: names, colours, effort, play/pause/scrub controls."""
    duration = max(float(s.time[-1]) for s in sols)
    rows = []
    for k, (sol, label) in enumerate(zip(sols, labels, strict=True)):
        rgb = ",".join(str(int(c * 255)) for c in BODY_COLORS[k % len(BODY_COLORS)])
        rows.append(f'<div><span class="swatch" style="background: rgb({rgb})"></span>'
                    f"{html.escape(label)}: {html.escape(sol.status)}, effort {sol.effort:.3f} s, "
                    f"lift time {float(sol.time[-1]):.2f} s</div>")
    return f"""<div id="liftsim-overlay"><b>{html.escape(title)}</b>{''.join(rows)}
<div style="margin-top: 4px"><button onclick="lsPlay()">&#9654; play</button>
<button onclick="viewer.animator.pause()">&#10074;&#10074; pause</button>
<input id="ls-time" type="range" min="0" max="{duration:.4f}" step="0.01" value="0"
 style="width: 200px; vertical-align: middle" oninput="lsSeek(this.value)">
<span id="ls-clock">0.00 s</span></div></div>
<script>
function lsPlay() {{
  var a = viewer.animator;
  if (a.time >= a.duration - 1e-3) a.reset();
  a.play();
}}
function lsSeek(t) {{
  var a = viewer.animator; a.pause(); a.seek(parseFloat(t)); a.display_progress(parseFloat(t));
  document.getElementById("ls-time").value = t;
}}
// "lift.html#t=1.2" opens paused at 1.2 s (a still for screenshots and reports).
var lsStill = /[#&]t=([0-9.]+)/.exec(location.hash);
if (lsStill) lsSeek(lsStill[1]);
setInterval(function () {{
  var a = viewer.animator; if (!a) return;
  document.getElementById("ls-clock").textContent = a.time.toFixed(2) + " s";
  if (a.playing) document.getElementById("ls-time").value = a.time;
}}, 100);
</script>"""
