"""The package itself: the stubs declare exactly what the extension offers, help() shows the
docstrings, long calls release the GIL, and the build tree documents its paths."""

import ast
import pathlib
import pydoc
import threading
import time

import numpy as np

import endo
from endo import _endo

STUB = pathlib.Path(endo.__file__).with_name("_endo.pyi")


def stub_names():
    tree = ast.parse(STUB.read_text())
    top, members = set(), {}
    for node in tree.body:
        if isinstance(node, (ast.ClassDef, ast.FunctionDef)):
            top.add(node.name)
        elif isinstance(node, ast.AnnAssign):
            top.add(node.target.id)
        if isinstance(node, ast.ClassDef):
            names = set()
            for item in node.body:
                if isinstance(item, ast.FunctionDef):
                    names.add(item.name)
                elif isinstance(item, ast.AnnAssign):
                    names.add(item.target.id)
            members[node.name] = names
    return top, members


def test_stubs_declare_exactly_the_extension():
    top, members = stub_names()
    public = {n for n in dir(_endo) if not n.startswith("_")}
    assert public == top - {"__version__"}
    for cls, names in members.items():
        obj = getattr(_endo, cls)
        if issubclass(obj, BaseException):
            continue
        real = {n for n in vars(obj) if not n.startswith("_")}
        real |= {n for n in ("__enter__", "__exit__", "__len__") if n in vars(obj)}
        # pybind11 gives classes without a constructor an __init__ that raises.
        if not (obj.__init__.__doc__ or "").startswith("Initialize self"):
            real.add("__init__")
        declared = {n for n in names if not n.startswith("_") or n in real}
        assert real == declared, cls


def test_help_shows_docstrings():
    text = pydoc.render_doc(endo.Robot, renderer=pydoc.plaintext)
    assert "Forward kinematics: every disc frame" in text
    assert "theta1_deg" in text
    assert "Cosserat-rod statics" in pydoc.render_doc(endo.Robot.solve_cosserat)
    assert "digital twin" in endo.Twin.__doc__ or "endo-twin" in endo.Twin.__doc__
    for name in endo.__all__:
        assert getattr(endo, name).__doc__, name


def test_batched_fk_releases_the_gil(robot):
    t1 = np.zeros((400_000, 3))
    t2 = np.full((400_000, 3), 30.0)
    ticks = []
    done = threading.Event()

    def work():
        for _ in range(4):  # about 0.5 s inside C++
            robot.tip_positions(t1, t2)
        done.set()

    worker = threading.Thread(target=work)
    worker.start()
    while not done.is_set():
        ticks.append(time.perf_counter())
        time.sleep(0.001)
    worker.join()
    # The main thread kept running while the worker was inside the C++ calls (holding the GIL,
    # it would get one tick between calls: at most 5).
    assert len(ticks) >= 15


def test_version_matches_the_project():
    source = pathlib.Path(endo.default_robot_path()).parent.parent
    cmake = (source / "CMakeLists.txt").read_text()
    assert f"VERSION {endo.__version__}" in cmake
