"""The rendered URDF: parsed alike by Pinocchio and yourdfpy, and its input checks."""

from __future__ import annotations

import io
import math

import numpy as np
import pinocchio as pin
import pytest
import yourdfpy
from helpers import SUBJECT_IDS, SUBJECTS, random_q

from liftsim._validation import check_vector
from liftsim.body import model as lm
from liftsim.errors import InputError, LiftsimError

#: yourdfpy link names that Pinocchio carries as frames of the same name.
LINKS = ("feet", "shank", "thigh", "trunk", "upper_arm", "forearm", "grip", "heel", "toe",
         "l5s1", "wrist", "head")

#: Range of motion written in the xacro's header, degrees.
ROM_DEG = {"ankle": (-50, 20), "knee": (0, 135), "hip": (-30, 125), "shoulder": (-60, 180),
           "elbow": (0, 150)}


@pytest.fixture(scope="module", params=SUBJECTS, ids=SUBJECT_IDS)
def parsed(request, tmp_path_factory):
    """(HumanModel, yourdfpy.URDF loaded from a temporary file)."""
    height, mass = request.param
    human = lm.load_model(height, mass)
    path = tmp_path_factory.mktemp("urdf") / "human5.urdf"
    path.write_text(human.urdf)
    urdf = yourdfpy.URDF.load(str(path), load_meshes=False, build_scene_graph=True)
    return human, urdf


def test_yourdfpy_sees_the_same_joints_and_links(parsed):
    human, urdf = parsed
    assert tuple(urdf.actuated_joint_names) == lm.JOINT_NAMES
    assert urdf.base_link == "feet"
    assert set(LINKS) == set(urdf.link_map)
    for name in LINKS:
        assert human.model.existFrame(name), name
    for name in lm.POINT_NAMES:
        assert human.model.existFrame(name), name


def test_yourdfpy_and_pinocchio_agree_on_limits_and_inertias(parsed):
    human, urdf = parsed
    model = human.model
    for k, name in enumerate(lm.JOINT_NAMES):
        limit = urdf.joint_map[name].limit
        assert limit.lower == pytest.approx(human.lower_limits[k], abs=1e-12)
        assert limit.upper == pytest.approx(human.upper_limits[k], abs=1e-12)
        assert limit.velocity == pytest.approx(human.velocity_limits[k], abs=1e-12)
        lo, hi = ROM_DEG[name]
        assert math.degrees(human.lower_limits[k]) == pytest.approx(lo, abs=1e-9)
        assert math.degrees(human.upper_limits[k]) == pytest.approx(hi, abs=1e-9)
    for joint, link in enumerate(("feet", *lm.SEGMENT_NAMES)):
        inertial = urdf.link_map[link].inertial
        assert inertial.mass == pytest.approx(model.inertias[joint].mass, rel=1e-12)
        np.testing.assert_allclose(inertial.origin[:3, 3], model.inertias[joint].lever, atol=1e-12)
        np.testing.assert_allclose(inertial.inertia, model.inertias[joint].inertia, atol=1e-12)


def test_yourdfpy_and_pinocchio_agree_on_frame_placements(parsed):
    human, urdf = parsed
    model = human.model
    data = model.createData()
    rng = np.random.default_rng(2)
    for q in random_q(human, rng, 25):
        urdf.update_cfg(dict(zip(lm.JOINT_NAMES, q, strict=True)))
        pin.framesForwardKinematics(model, data, q)
        for name in LINKS:
            expected = urdf.get_transform(frame_to=name, frame_from="feet")
            actual = data.oMf[human.frame_id(name)].homogeneous
            np.testing.assert_allclose(actual, expected, atol=1e-12, err_msg=name)


def test_yourdfpy_parses_from_a_string():
    human = lm.load_model(1.8, 96.8)
    urdf = yourdfpy.URDF.load(io.StringIO(human.urdf), load_meshes=False, build_scene_graph=True)
    urdf.update_cfg({"hip": 1.0, "shoulder": 0.5})
    data = human.model.createData()
    q = np.array([0.0, 0.0, 1.0, 0.5, 0.0])
    pin.framesForwardKinematics(human.model, data, q)
    np.testing.assert_allclose(urdf.get_transform("grip", "feet"),
                               data.oMf[human.frame_id("grip")].homogeneous, atol=1e-12)


def test_mesh_paths_resolve_to_files():
    human = lm.load_model(1.8, 96.8)
    urdf = yourdfpy.URDF.load(io.StringIO(human.urdf), load_meshes=False, build_scene_graph=False)
    meshes = [v.geometry.mesh.filename for link in urdf.robot.links for v in link.visuals
              if v.geometry.mesh is not None]
    assert meshes, "the mesh variant has mesh visuals"
    for uri in meshes:
        assert uri.startswith("file://"), uri
        assert lm.Path(uri.removeprefix("file://")).is_file(), uri


def test_simple_visual_has_the_same_dynamics():
    mesh = lm.load_model(1.8, 96.8, "mesh").model
    simple = lm.load_model(1.8, 96.8, "simple")
    assert "<mesh" not in simple.urdf
    for i in range(mesh.njoints):
        np.testing.assert_allclose(simple.model.inertias[i].toDynamicParameters(),
                                   mesh.inertias[i].toDynamicParameters(), atol=0)
        np.testing.assert_allclose(simple.model.jointPlacements[i].homogeneous,
                                   mesh.jointPlacements[i].homogeneous, atol=0)


def test_models_are_cached_and_uncached_render_is_identical():
    assert lm.load_model(1.8, 96.8) is lm.load_model(1.8, 96.8)
    assert lm.render_urdf.__wrapped__(1.8, 96.8, "mesh") == lm.load_model(1.8, 96.8).urdf


def test_frame_id_of_unknown_point_raises():
    human = lm.load_model(1.8, 96.8)
    with pytest.raises(LiftsimError, match="nose"):
        human.frame_id("nose")


# -- bad input ---------------------------------------------------------------------------
BAD_HEIGHTS = [0.99, 2.31, -1.8, float("nan"), float("inf")]
BAD_MASSES = [19.99, 250.01, 0.0, float("nan"), float("-inf")]


def _assert_names(error: InputError, field: str, value: float, accepted: str) -> None:
    message = str(error)
    assert error.field == field
    assert field in message
    assert repr(float(value)) in message
    assert accepted in message


@pytest.mark.parametrize("loader", [lm.render_urdf, lm.load_model], ids=["render", "load"])
@pytest.mark.parametrize("height", BAD_HEIGHTS)
def test_bad_height_is_refused(loader, height):
    with pytest.raises(InputError) as info:
        loader(height, 70.0)
    _assert_names(info.value, "subject.height", height, "[1, 2.3] m")
    assert isinstance(info.value, ValueError)


@pytest.mark.parametrize("loader", [lm.render_urdf, lm.load_model], ids=["render", "load"])
@pytest.mark.parametrize("mass", BAD_MASSES)
def test_bad_mass_is_refused(loader, mass):
    with pytest.raises(InputError) as info:
        loader(1.75, mass)
    _assert_names(info.value, "subject.mass", mass, "[20, 250] kg")


def test_range_ends_are_accepted():
    assert lm.load_model(1.0, 20.0).model.nq == 5
    assert lm.load_model(2.3, 250.0).model.nq == 5


def test_bad_visual_is_refused():
    with pytest.raises(InputError, match="visual"):
        lm.render_urdf(1.8, 96.8, "wireframe")


def test_non_numeric_height_is_refused():
    with pytest.raises(InputError, match="subject.height"):
        lm.render_urdf("tall", 70.0)
    with pytest.raises(InputError, match="subject.height"):
        lm.load_model("tall", 70.0)


@pytest.mark.parametrize(
    "value",
    [np.zeros(4), np.zeros(6), [], np.zeros((1, 5)), np.zeros((2, 5)), [0, 0, float("nan"), 0, 0],
     ["a", 0, 0, 0, 0]],
    ids=["size4", "size6", "empty", "row", "matrix", "nan", "text"],
)
def test_check_vector_refuses_wrong_vectors(value):
    with pytest.raises(InputError) as info:
        check_vector("posture.q", value, 5)
    assert info.value.field == "posture.q"
    assert "posture.q" in str(info.value)
    assert "a list of 5 finite numbers" in str(info.value)


def test_check_vector_accepts_good_vectors():
    np.testing.assert_array_equal(check_vector("q", [1, 2, 3, 4, 5], 5), [1.0, 2, 3, 4, 5])
    np.testing.assert_array_equal(check_vector("q", np.ones((5, 1)), 5), np.ones(5))
    assert check_vector("q", (0,) * 5, 5).dtype == float



def _arm_points(human, q: np.ndarray) -> dict[str, np.ndarray]:
    data = human.model.createData()
    pin.framesForwardKinematics(human.model, data, q)
    points = {name: data.oMf[human.frame_id(name)].translation[[0, 2]].copy()
              for name in ("grip", "wrist")}
    points["elbow"] = data.oMi[human.model.getJointId("elbow")].translation[[0, 2]].copy()
    return points


@pytest.mark.parametrize("along", [0.0, 0.5, 1.0, 2.0])
def test_the_grip_lies_its_hand_lengths_beyond_the_wrist(along):
    height = 1.75
    human = lm.load_model(height, 70.0, grip_along_hand=along)
    assert human.grip_along_hand == along
    rng = np.random.default_rng(7)
    for _ in range(3):
        p = _arm_points(human, rng.uniform(-0.5, 1.5, 5))
        forearm = (p["wrist"] - p["elbow"]) / np.linalg.norm(p["wrist"] - p["elbow"])
        # on the forearm's line, beyond the wrist by the hand lengths asked for
        np.testing.assert_allclose(p["grip"] - p["wrist"], along * 0.108 * height * forearm,
                                   atol=1e-9)
    default = lm.load_model(height, 70.0)
    assert default.grip_along_hand == 0.5  # the paper's: the middle of the hand
    assert lm.load_model(height, 70.0, grip_along_hand=0.5) is default


def test_a_grip_outside_its_range_names_the_field():
    with pytest.raises(InputError, match="task.grip_along_hand"):
        lm.load_model(1.75, 70.0, grip_along_hand=2.5)
    from liftsim.task import Posture, Task

    with pytest.raises(InputError, match="task.grip_along_hand"):
        Task(load=5.0, box_width=0.3, box_height=0.2, duration=2.0,
             start=Posture(box_center=(0.5, 0.2)), end=Posture(box_center=(0.5, 1.0)),
             grip_along_hand=-0.1)
