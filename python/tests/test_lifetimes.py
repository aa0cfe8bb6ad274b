"""No Python program can make an object outlive what it points into (issue 27, item 1).

Every list type (a dataset's line_sets and frames, a frame's lines, vanishing_points and
ground_points, a result's frames) is driven through clear, reassignment, growth, pop, slicing,
del, extend, insert and assignment of an element while elements (and their members) are held.
A held element behaves as an object of a Python list does: while it is in the list it is the
list's element (changing it changes the list, at its new index after a shift); once it leaves
the list it keeps its values. CTest runs this file in the Release build (python_module) and, with
the module built under AddressSanitizer and its runtime preloaded, in the sanitizer build
(python_lifetimes_asan): before the lists followed their elements, these sequences read freed
memory (a crash or a sanitizer report) or another element's values.
"""

import copy
import gc

import numpy as np
import pytest

import groundcal

N = 5


def line(i):
    return groundcal.LineObservation(set=f"s{i}", index=i,
                                     points=[[i, 10.0 * i], [i + 0.5, 10.0 * i + 1], [i + 1, 7.0]])


def frame(i):
    f = groundcal.Frame(id=f"frame-{i:03d}", time=float(i))
    f.lines = [line(i), line(i + 100)]
    f.vanishing_points = [groundcal.VanishingPointObservation(set=f"s{i}", point=[i, -i])]
    f.ground_points = [groundcal.GroundPointObservation(ground=[i, 2 * i], pixel=[3 * i, 4 * i])]
    f.truth = groundcal.GroundPose(yaw=i, pitch=-1.0, roll=0.5, height=1.0 + i, lateral=0.1 * i)
    return f


def frame_result(i):
    r = groundcal.FrameResult()
    r.id = f"frame-{i:03d}"
    r.ok = True
    r.pose = groundcal.GroundPose(yaw=i, height=1.0 + i)
    r.sigma = groundcal.GroundPose(yaw=0.01 * i, height=0.001 * i)
    r.warnings = [f"warning {i}"]
    return r


def points_of(line):
    return tuple(map(tuple, line.points.tolist()))


# Each list type: its owner, the attribute, an element i, what an element reads (deep: its own
# lists and members, so that freed memory or another element shows), and a change of an element.
SPECS = {
    "LineSetList": (
        groundcal.Dataset, "line_sets",
        lambda i: groundcal.LineSet(name=f"s{i}", direction_deg=i, offsets=[i, i + 0.5, i + 1.0]),
        lambda s: (s.name, s.direction_deg, tuple(s.offsets)),
        lambda s, v: setattr(s, "offsets", [v, v + 1.0])),
    "FrameList": (
        groundcal.Dataset, "frames", frame,
        lambda f: (f.id, f.time, tuple(points_of(x) for x in f.lines),
                   tuple(tuple(v.point) for v in f.vanishing_points),
                   tuple(tuple(g.ground) + tuple(g.pixel) for g in f.ground_points),
                   f.truth.height),
        lambda f, v: setattr(f, "id", f"changed-{v}")),
    "LineObservationList": (
        groundcal.Frame, "lines", line,
        lambda x: (x.set, x.index, points_of(x)),
        lambda x, v: setattr(x, "points", [[v, v], [v, v + 1]])),
    "VanishingPointList": (
        groundcal.Frame, "vanishing_points",
        lambda i: groundcal.VanishingPointObservation(set=f"s{i}", point=[i, 0.5 * i]),
        lambda p: (p.set, tuple(p.point)),
        lambda p, v: setattr(p, "point", [v, v])),
    "GroundPointList": (
        groundcal.Frame, "ground_points",
        lambda i: groundcal.GroundPointObservation(ground=[i, -i], pixel=[100 + i, 200 + i]),
        lambda g: (tuple(g.ground), tuple(g.pixel)),
        lambda g, v: setattr(g, "ground", [v, v])),
    "FrameResultList": (
        groundcal.Result, "frames", frame_result,
        lambda r: (r.id, r.ok, r.pose.yaw, r.pose.height, r.sigma.yaw, tuple(r.warnings)),
        lambda r, v: setattr(r, "id", f"changed-{v}")),
}


class Case:
    def __init__(self, name):
        owner, self.attr, self.make, self.read, self.change = SPECS[name]
        self.owner = owner()
        setattr(self.owner, self.attr, [self.make(i) for i in range(N)])
        self.list = getattr(self.owner, self.attr)
        assert type(self.list).__name__ == name
        self.was = [self.read(self.make(i)) for i in range(N + 200)]

    def values(self):
        return [self.read(e) for e in self.list]

    def assert_owned(self, held, index):
        """`held` is the list's element at `index`: the same object, and changing it changes
        the list."""
        assert self.list[index] is held
        self.change(held, 9000 + index)
        assert self.read(self.list[index]) == self.read(held)


LISTS = sorted(SPECS)


@pytest.mark.parametrize("name", LISTS)
def test_clear_while_held(name):
    c = Case(name)
    held = c.list[1]
    c.list.clear()
    gc.collect()
    assert len(c.list) == 0
    assert c.read(held) == c.was[1]
    c.change(held, 1.5)  # still an object of its own
    c.list.append(held)
    assert c.read(c.list[0]) == c.read(held)


@pytest.mark.parametrize("name", LISTS)
def test_reassignment_while_held(name):
    c = Case(name)
    held, last = c.list[1], c.list[N - 1]
    setattr(c.owner, c.attr, [c.make(7)])
    assert c.read(held) == c.was[1] and c.read(last) == c.was[N - 1]
    assert c.values() == [c.was[7]]
    setattr(c.owner, c.attr, [held, held, last])  # from elements that left the list
    assert c.values() == [c.was[1], c.was[1], c.was[N - 1]]
    setattr(c.owner, c.attr, c.list)  # from itself
    assert c.values() == [c.was[1], c.was[1], c.was[N - 1]]


@pytest.mark.parametrize("name", LISTS)
def test_growth_by_append_in_a_loop_while_held(name):
    c = Case(name)
    first, third = c.list[0], c.list[3]
    for _ in range(300):  # reallocates the storage several times
        c.list.append(first)
    assert len(c.list) == N + 300
    assert c.read(first) == c.was[0] and c.read(third) == c.was[3]
    assert all(v == c.was[0] for v in c.values()[N:])
    c.assert_owned(first, 0)
    c.assert_owned(third, 3)
    for i in range(200):
        c.list.append(c.make(i))
    assert c.read(c.list[-1]) == c.was[199]
    c.assert_owned(third, 3)


@pytest.mark.parametrize("name", LISTS)
def test_pop_while_held(name):
    c = Case(name)
    e0, e2, e4 = c.list[0], c.list[2], c.list[4]
    popped = c.list.pop(0)
    assert popped is e0 and c.read(popped) == c.was[0]
    assert c.read(e2) == c.was[2] and c.read(e4) == c.was[4]
    c.assert_owned(e2, 1)
    last = c.list.pop()
    assert last is e4 and c.read(last) == c.was[4]
    fresh = c.list.pop(-3)  # an element no one held
    assert c.read(fresh) == c.was[1]
    assert [c.read(e) for e in c.list] == [c.read(e2), c.was[3]]
    c.change(popped, 3.0)  # no longer the list's
    assert c.read(c.list[0]) == c.read(e2)
    with pytest.raises(IndexError):
        c.list.pop(5)
    c.list.clear()
    with pytest.raises(IndexError):
        c.list.pop()


@pytest.mark.parametrize("name", LISTS)
def test_slicing_while_held(name):
    c = Case(name)
    e1, e4 = c.list[1], c.list[4]
    part = c.list[1:3]  # a new list of copies
    assert [c.read(e) for e in part] == c.was[1:3]
    assert part[0] is not e1
    c.list[0:3] = [c.make(8)]  # fewer than it replaces
    assert c.read(e1) == c.was[1]
    assert c.values() == [c.was[8], c.was[3], c.was[4]]
    c.assert_owned(e4, 2)
    c.list[1:1] = [c.make(i) for i in range(20, 30)]  # an insertion that grows the storage
    c.assert_owned(e4, 12)
    mine = c.read(e4)
    c.list[::2] = [c.make(i) for i in range(40, 47)]  # an extended slice, in place
    assert c.read(e4) == mine and c.list[12] is not e4 and c.read(c.list[12]) == c.was[46]
    assert [c.read(e) for e in part] == c.was[1:3]
    with pytest.raises(ValueError):
        c.list[::2] = [c.make(1)]
    assert c.read(c.list[-2]) == c.was[3]
    assert [c.read(e) for e in c.list[::-3]] == c.values()[::-3]


@pytest.mark.parametrize("name", LISTS)
def test_del_while_held(name):
    c = Case(name)
    e1, e3 = c.list[1], c.list[3]
    del c.list[1]
    assert c.read(e1) == c.was[1]
    c.assert_owned(e3, 2)
    mine = c.read(e3)
    del c.list[0:2]  # elements 0 and 2
    assert c.list[0] is e3 and c.read(e3) == mine
    del c.list[-1:]
    assert c.values() == [mine]
    del c.list[::1]
    assert len(c.list) == 0 and c.read(e3) == mine
    with pytest.raises(IndexError):
        del c.list[0]


@pytest.mark.parametrize("name", LISTS)
def test_extend_while_held(name):
    c = Case(name)
    e2 = c.list[2]
    c.list.extend(c.list)  # with itself
    assert len(c.list) == 2 * N and c.read(c.list[N + 2]) == c.was[2]
    c.assert_owned(e2, 2)
    c.list.extend([e2] * 100)
    c.list.extend(c.make(i) for i in range(3))
    assert len(c.list) == 2 * N + 103 and c.read(c.list[-1]) == c.was[2]
    c.assert_owned(e2, 2)
    with pytest.raises(TypeError, match=name):
        c.list.extend([1, 2])


@pytest.mark.parametrize("name", LISTS)
def test_insert_while_held(name):
    c = Case(name)
    e0, e4 = c.list[0], c.list[4]
    c.list.insert(0, c.make(9))
    c.assert_owned(e0, 1)
    c.assert_owned(e4, 5)
    for _ in range(100):  # every one shifts and some reallocate
        c.list.insert(0, e4)
    c.list.insert(-1, c.make(11))
    c.list.insert(10**6, c.make(12))
    c.list.insert(-10**6, c.make(13))
    assert c.read(c.list[0]) == c.was[13] and c.read(c.list[-1]) == c.was[12]
    c.assert_owned(e0, 102)
    c.assert_owned(e4, 107)


@pytest.mark.parametrize("name", LISTS)
def test_assigning_an_element_while_held(name):
    c = Case(name)
    e1, e2 = c.list[1], c.list[2]
    c.list[1] = c.make(7)
    assert c.read(e1) == c.was[1] and c.read(c.list[1]) == c.was[7]
    c.list[1] = c.list[2]  # one element of the list from another
    assert c.read(c.list[1]) == c.was[2] and c.list[1] is not e2
    c.assert_owned(e2, 2)
    c.list[-1] = e1
    assert c.read(c.list[4]) == c.was[1]
    with pytest.raises(IndexError):
        c.list[5] = e1


@pytest.mark.parametrize("name", LISTS)
def test_iterating_while_the_list_grows(name):
    c = Case(name)
    seen = []
    for e in c.list:  # as a Python list: the loop sees what it appends
        seen.append(c.read(e))
        if len(c.list) < 40:
            c.list.append(e)
    assert len(seen) == 40 and seen[:N] == c.was[:N] and seen[N] == c.was[0]


@pytest.mark.parametrize("name", LISTS)
def test_the_list_keeps_its_owner_alive(name):
    owner, attr, make, read, _ = SPECS[name]
    lst = getattr(owner(), attr)
    gc.collect()
    for i in range(50):
        lst.append(make(i))
    assert read(lst[49]) == read(make(49))


def test_a_frames_members_and_lines_held_across_the_frame_lists_changes():
    d = groundcal.Dataset()
    d.frames = [frame(i) for i in range(N)]
    lines, line1 = d.frames[1].lines, d.frames[1].lines[1]
    vp, gp, truth = d.frames[1].vanishing_points[0], d.frames[1].ground_points[0], d.frames[1].truth
    point = vp.point
    d.frames.insert(0, frame(9))
    d.frames.extend(frame(i) for i in range(100))  # grows the frames' storage
    # Everything still is frame 1's, now d.frames[2]: changing it changes the dataset.
    assert d.frames[2].lines is lines and lines[1] is line1
    line1.points = [[5.0, 6.0], [7.0, 8.0]]
    np.testing.assert_array_equal(d.frames[2].lines[1].points, [[5.0, 6.0], [7.0, 8.0]])
    truth.height = 4.5
    assert d.frames[2].truth.height == 4.5
    vp.point = [1.0, 2.0]
    assert tuple(d.frames[2].vanishing_points[0].point) == (1.0, 2.0)
    assert tuple(point) == (1.0, -1.0)  # read earlier: a copy
    with pytest.raises(ValueError):
        point[0] = 3.0  # read-only
    # The frame leaves the list: all of it stays with what is held.
    d.frames.clear()
    gc.collect()
    assert len(lines) == 2 and points_of(lines[0]) == points_of(line(1))
    assert points_of(line1) == ((5.0, 6.0), (7.0, 8.0))
    assert truth.height == 4.5 and tuple(vp.point) == (1.0, 2.0)
    assert tuple(gp.ground) == (1.0, 2.0) and tuple(gp.pixel) == (3.0, 4.0)
    lines.append(line(3))
    assert len(lines) == 3


def test_lines_held_when_the_frames_are_reassigned_or_popped():
    d = groundcal.Dataset()
    d.frames = [frame(i) for i in range(N)]
    held = [d.frames[i].lines[0] for i in range(N)]
    d.frames.pop(0)
    d.frames = []
    gc.collect()
    assert [points_of(x) for x in held] == [points_of(line(i)) for i in range(N)]
    result = groundcal.Result()
    result.frames = [frame_result(i) for i in range(N)]
    pose, sigma = result.frames[3].pose, result.frames[3].sigma
    result.frames.clear()
    assert (pose.height, sigma.yaw) == (4.0, 0.03)


def test_find_line_set_held_across_the_line_sets_changes():
    d = groundcal.Dataset()
    d.line_sets = [groundcal.LineSet(name=f"s{i}", offsets=[i, i + 1.0]) for i in range(N)]
    s3 = d.find_line_set("s3")
    d.line_sets.pop(0)
    assert d.line_sets[2] is s3
    d.line_sets.clear()
    assert s3.name == "s3" and s3.offsets == [3.0, 4.0]


def test_members_held_across_their_assignment():
    f = frame(2)
    truth = f.truth
    f.truth = None
    assert truth.height == 3.0
    f.truth = groundcal.GroundPose(height=7.0)
    assert truth.height == 3.0 and f.truth.height == 7.0
    d = groundcal.Dataset()
    board = groundcal.Checkerboard()
    board.views = [np.arange(8.0).reshape(4, 2)] * 3
    board.board_origin_on_ground = [1.0, 2.0]
    d.checkerboard = board
    held = d.checkerboard
    d.checkerboard = None
    gc.collect()
    assert len(held.views) == 3 and held.views[2][3].tolist() == [6.0, 7.0]
    assert tuple(held.board_origin_on_ground) == (1.0, 2.0)
    camera = d.camera
    d.camera = groundcal.Camera(width=64, height=48, distortion=[0.1, 0.0, 0.0, 0.0])
    assert camera.width == 0 and d.camera.width == 64
    r = groundcal.Result()
    r.mount = groundcal.GroundPose(height=1.25)
    mount, summary = r.mount, r.summary
    r.mount = None
    r.summary = groundcal.ResultSummary()
    assert mount.height == 1.25 and r.mount is None
    summary.frames = 3
    assert r.summary.frames == 0


def test_copies_stay_apart():
    d = groundcal.Dataset()
    d.frames = [frame(i) for i in range(N)]
    kept = copy.copy(d.frames[1])
    d.frames.clear()
    assert kept.id == "frame-001" and points_of(kept.lines[0]) == points_of(line(1))
