"""The creature drawn by its appearance (issue 14): a cat in a cat's colours where its body
projects, a robot preset not in dog colours whatever its legs, the dog as before, and every
creature's bounding box inside the frame (a tall biped, a small cat, a big horse)."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from gaitflow.blocks.locomotion.appearance import PRESET_LOOKS
from gaitflow.blocks.locomotion.creature import creature_to_dict, parse_creature
from gaitflow.blocks.locomotion.scaling import make_creature, template_name
from gaitflow.diagrams import shipped
from gaitflow.diagrams.model.yamlio import load_file
from gaitflow.viz.creature_model import AnimalGeometry
from gaitflow.viz.recording import Recording
from gaitflow.viz.scene import VIEWS, Scene, framing


def creature(name: str) -> dict:
    return creature_to_dict(parse_creature(load_file(shipped.path("creatures", f"{name}.yaml"))))


def new_creature(like: str, legs: int, mass: float, leg_length: float) -> dict:
    template = load_file(shipped.path("creatures", f"{template_name(like, legs)}.yaml"))
    return make_creature(template, legs, mass, leg_length, like=like)


def standing(data: dict, seconds: float = 1.0) -> Recording:
    """A recording of the creature standing still at its height, heading +x."""
    c = parse_creature(data)
    t = np.linspace(0.0, seconds, 11)
    signals = {"body.c": np.tile([0.0, 0.0, c.height], (len(t), 1)), "body.rpy": np.zeros((len(t), 3))}
    return Recording(Path("standing"), t, signals, {"metrics": {}}, {"name": c.name, "params": {"creature": data}})


def box_corners(g: AnimalGeometry, c: np.ndarray) -> np.ndarray:
    lo, hi = g.bounds()
    return np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])]) + c


def rgb(color) -> np.ndarray:
    return np.asarray(color) * 255.0


def test_the_cat_is_drawn_in_the_cat_colours_where_its_body_is():
    """The pixels around the projected middle of the cat's back are the tabby's orange (or
    its darker stripes), not the German Shepherd's tan and black."""
    rec = standing(creature("cat"))
    with Scene(rec, size=(320, 240), view="side", overlays=(), caption=False, terrain_step=1.0) as scene:
        img = scene.frame(0.5).astype(float)
        g = scene.track.geometry
        u, v = scene.project([[0.5 * (g.front_x + g.rear_x), 0.0, g.creature.height + 0.15 * g.H]])[0]
    patch = img[int(v) - 3:int(v) + 4, int(u) - 12:int(u) + 13].reshape(-1, 3)
    cat, dog = PRESET_LOOKS["cat"]["colors"], PRESET_LOOKS["dog"]["colors"]

    def nearest(px):   # the palette colour nearest a pixel, up to shading (compare hues, not brightness)
        def d(col):
            a, b = px / (np.linalg.norm(px) + 1e-9), rgb(col) / np.linalg.norm(rgb(col))
            return float(np.linalg.norm(a - b))
        return min([("cat", d(cat[k])) for k in ("body", "markings")] + [("dog", d(dog[k])) for k in ("body", "markings")],
                   key=lambda x: x[1])[0]
    votes = [nearest(px) for px in patch]
    assert votes.count("cat") > 0.8 * len(votes), votes
    # and orange: red well above blue, as the tabby's coat
    assert np.mean(patch[:, 0] - patch[:, 2]) > 60


def test_a_four_legged_robot_is_not_drawn_in_dog_colours():
    dog = creature("dog")
    as_robot = dict(dog, appearance={"preset": "robot"})
    bare = {k: v for k, v in dog.items() if k != "appearance"}
    for data in (as_robot, bare):
        g = AnimalGeometry(data)
        assert g.n_legs == 4 and g.look.preset == "robot"
        colours = {tuple(c) for c in np.unique(g.body_mesh().point_data["rgb"], axis=0)}
        dog_coat = tuple((np.asarray(PRESET_LOOKS["dog"]["colors"]["body"]) * 255).astype(np.uint8))
        assert dog_coat not in colours and not g.ears and g.tail_length == 0
    shepherd = AnimalGeometry(dog)
    colours = {tuple(c) for c in np.unique(shepherd.body_mesh().point_data["rgb"], axis=0)}
    assert len(colours) == 2       # tan coat and black saddle, as the shipped pictures


def test_each_preset_draws_its_own_parts():
    cat = AnimalGeometry(creature("cat"))
    horse = AnimalGeometry(creature("horse"))
    biped = AnimalGeometry(new_creature("biped", 2, 60.0, 0.9))
    spider = AnimalGeometry(new_creature("spider", 8, 0.5, 0.12))
    assert (cat.look.head, cat.look.tail, horse.look.feet, horse.look.mane) == ("round", "thin", "hooves", True)
    assert biped.upright and biped.tail_length == 0 and spider.look.build == "abdomen"
    # the horse's head is long and narrow, the cat's about as wide as it is long
    for g, lo_ratio, hi_ratio in ((horse, 2.0, 4.0), (cat, 0.7, 1.3)):
        b = g.head_mesh().bounds
        assert lo_ratio < (b[1] - b[0]) / (b[3] - b[2]) < hi_ratio
    # the biped's head sits on top of its trunk: above everything else of the body
    lo, hi = biped.bounds()
    assert hi[2] > 0.5 * biped.H + 0.5 * biped.head_length
    # the spider's abdomen is behind its hind hips
    body = spider.body_mesh().bounds
    assert body[0] < spider.rear_x - 0.5 * spider.W


@pytest.mark.parametrize("name, data", [
    ("dog", lambda: creature("dog")), ("cat", lambda: creature("cat")), ("horse", lambda: creature("horse")),
    ("biped", lambda: new_creature("biped", 2, 60.0, 0.9)), ("spider", lambda: new_creature("spider", 8, 0.5, 0.12)),
])
def test_the_whole_creature_is_in_the_frame_and_fills_it(name, data):
    """The bounding box (body, legs to the ground, head, tail) projects inside the image in
    every view, and fills a fair part of it: a tall biped is not a close-up of its knees,
    a cat not a speck."""
    rec = standing(data())
    with Scene(rec, size=(160, 120), overlays=(), caption=False, terrain_step=1.0) as scene:
        for view in VIEWS:
            scene.view = view
            scene._camera_path()
            scene.set_time(0.5)
            uv = scene.project(box_corners(scene.track.geometry, scene.track.c[0]))
            assert np.all(np.isfinite(uv)), (name, view)
            assert np.all((uv[:, 0] > 0) & (uv[:, 0] < 160) & (uv[:, 1] > 0) & (uv[:, 1] < 120)), (name, view, uv)
            span = uv.max(axis=0) - uv.min(axis=0)
            if view != "top":      # from above, a biped is mostly its shoulders
                assert max(span[0] / 160, span[1] / 120) > 0.35, (name, view, span)


def test_the_dogs_framing_is_as_before():
    """4.6 body lengths (3.68 m) in the follow view, aiming 0.35 of its height below the c.o.g."""
    g = AnimalGeometry(creature("dog"))
    aim, size = framing(g)
    assert VIEWS["follow"][2] * size == pytest.approx(4.6 * 0.8, rel=0.005)
    assert VIEWS["side"][2] * size == pytest.approx(4.4 * 0.8, rel=0.005)
    assert aim[2] == pytest.approx(-0.35 * g.creature.height, abs=0.005)
    assert np.hypot(aim[0], aim[1]) < 0.02
