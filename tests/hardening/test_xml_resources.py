"""Hostile XML never costs much: bounded memory and time, a FracpinError, nothing read or fetched.

tests/test_urdf.py (robot) checks that each XML attack is refused. Here each
attack is fed to ``Robot.from_urdf`` in a fresh child process, which reports
its peak resident memory before and after (``VmHWM``) and the time the
call took, so that an expansion that happened anyway (and was refused later)
would show. The child also runs under an address-space limit, so that a
regression cannot take the machine down with it.
"""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

#: Extra peak memory allowed for one hostile document [MB].
MEMORY_BOUND_MB = 40.0
#: Time allowed for one hostile document [s] (generous: the machine is shared).
TIME_BOUND_S = 3.0

LAUGHS = "\n".join(
    f' <!ENTITY lol{i} "{f"&lol{i - 1};" * 10}">' for i in range(1, 10)
)  # each level 10x the previous: 10^9 "lol" if expanded

ATTACKS = {
    "billion_laughs": (
        '<?xml version="1.0"?><!DOCTYPE robot [<!ENTITY lol0 "lol">\n' + LAUGHS + "\n]>"
        '<robot name="&lol9;"><link name="a"/></robot>'
    ),
    "quadratic_blowup": (
        f'<?xml version="1.0"?><!DOCTYPE robot [<!ENTITY a "{"x" * 200_000}">]>'
        f'<robot name="{"&a;" * 2_000}"><link name="a"/></robot>'
    ),  # 400 MB if expanded
    "external_entity_file": (
        '<?xml version="1.0"?><!DOCTYPE robot [<!ENTITY x SYSTEM "file:///etc/passwd">]>'
        '<robot name="&x;"><link name="a"/></robot>'
    ),
    "external_entity_url": (
        '<?xml version="1.0"?><!DOCTYPE robot [<!ENTITY x SYSTEM "http://127.0.0.1:9/x">]>'
        '<robot name="&x;"><link name="a"/></robot>'
    ),
    "parameter_entity": (
        '<?xml version="1.0"?><!DOCTYPE robot [<!ENTITY % p SYSTEM "http://127.0.0.1:9/p.dtd">'
        " %p;]><robot name='r'><link name='a'/></robot>"
    ),
    "external_dtd": (
        '<?xml version="1.0"?><!DOCTYPE robot SYSTEM "http://127.0.0.1:9/robot.dtd">'
        "<robot name='r'><link name='a'/></robot>"
    ),
    "xinclude": (
        "<robot name='r' xmlns:xi='http://www.w3.org/2001/XInclude'>"
        "<xi:include href='/etc/passwd' parse='text'/><link name='a'/></robot>"
    ),
}

#: A valid one-joint robot; the heavy documents below add their load to it.
ARM = (
    "<link name='b'/><link name='l'><inertial><mass value='1'/><inertia ixx='1' iyy='1'"
    " izz='1' ixy='0' ixz='0' iyz='0'/></inertial></link><joint name='j' type='continuous'>"
    "<parent link='b'/><child link='l'/></joint>"
)

#: Costly documents without entities (refused by structure limits before any recursion).
HEAVY = {
    "deep_nesting": "<robot name='r'>" + ARM + "<a>" * 50_000 + "</a>" * 50_000 + "</robot>",
    "many_attributes": (
        "<robot name='r' " + " ".join(f"a{i}='x'" for i in range(20_000)) + ">" + ARM + "</robot>"
    ),
}

CHILD = textwrap.dedent(
    """
    import json, resource, socket, sys, time, warnings
    resource.setrlimit(resource.RLIMIT_AS, (3 << 30, 3 << 30))  # 3 GB: a blow-up fails here
    import fracpin as fp

    def refuse(self, address):
        raise AssertionError(f"network access to {address}")

    socket.socket.connect = refuse
    def peak_mb():
        # VmHWM belongs to this process's memory map (fresh at exec); ru_maxrss does not:
        # Linux carries it over from the parent (pytest) through fork and exec
        with open("/proc/self/status") as status:
            for line in status:
                if line.startswith("VmHWM:"):
                    return int(line.split()[1]) / 1024
        return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024

    text = sys.stdin.read()
    fp.Robot.from_urdf("<robot name='warm'><link name='b'/><link name='l'><inertial>"
                       "<mass value='1'/><inertia ixx='1' iyy='1' izz='1' ixy='0' ixz='0'"
                       " iyz='0'/></inertial></link><joint name='j' type='continuous'>"
                       "<parent link='b'/><child link='l'/></joint></robot>")
    before = peak_mb()
    start = time.perf_counter()
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            fp.Robot.from_urdf(text)
        outcome, message = "loaded", ""
    except fp.FracpinError as exc:
        outcome, message = type(exc).__name__, str(exc)
    except BaseException as exc:
        outcome, message = "LEAK " + type(exc).__name__, str(exc)
    elapsed = time.perf_counter() - start
    after = peak_mb()
    print(json.dumps({"outcome": outcome, "message": message[:500],
                      "seconds": elapsed, "extra_mb": after - before}))
    """
)


def attack(text: str) -> dict[str, object]:
    """Load ``text`` in a fresh, memory-limited child; its outcome, time and extra peak memory."""
    proc = subprocess.run(
        [sys.executable, "-c", CHILD], input=text, capture_output=True, text=True, timeout=300,
        check=False,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr[-2000:]
    return json.loads(proc.stdout.strip().splitlines()[-1])


def check(report: dict[str, object]) -> None:
    assert not str(report["outcome"]).startswith("LEAK"), report
    assert report["outcome"] != "loaded", report
    assert float(report["extra_mb"]) < MEMORY_BOUND_MB, report  # type: ignore[arg-type]
    assert float(report["seconds"]) < TIME_BOUND_S, report  # type: ignore[arg-type]
    assert "root:" not in str(report["message"]), "the content of /etc/passwd was read"


@pytest.mark.parametrize("name", list(ATTACKS))
def test_xml_attack_refused_with_bounded_memory_and_time(name: str) -> None:
    """Each XML attack raises a FracpinError within 40 MB extra memory and 3 s, reading nothing."""
    check(attack(ATTACKS[name]))


@pytest.mark.parametrize("name", list(HEAVY))
def test_heavy_document_refused_with_bounded_memory_and_time(name: str) -> None:
    """A deeply nested or attribute-stuffed document fails fast with a FracpinError."""
    check(attack(HEAVY[name]))


def test_the_child_sees_a_real_expansion() -> None:
    """Control: the child's memory measure does see a large allocation (the probe can fail)."""
    code = CHILD.replace("fp.Robot.from_urdf(text)", '(b"x" * (200 << 20)).count(b"y")')
    proc = subprocess.run(
        [sys.executable, "-c", code], input="", capture_output=True, text=True, timeout=300,
        check=False,
    )  # fmt: skip
    report = json.loads(proc.stdout.strip().splitlines()[-1])
    assert report["outcome"] == "loaded"
    assert float(report["extra_mb"]) > MEMORY_BOUND_MB


def test_network_is_never_touched_by_hostile_documents(tmp_path: Path) -> None:
    """Control: the child's socket guard does turn a connection attempt into a LEAK report."""
    code = CHILD.replace(
        "fp.Robot.from_urdf(text)", "socket.create_connection(('127.0.0.1', 9), timeout=1)"
    )
    proc = subprocess.run(
        [sys.executable, "-c", code], input="", capture_output=True, text=True, timeout=300,
        check=False,
    )  # fmt: skip
    report = json.loads(proc.stdout.strip().splitlines()[-1])
    assert report["outcome"] == "LEAK AssertionError"


def chain_urdf(n: int) -> str:
    """A valid serial chain of ``n`` revolute joints."""
    inertial = (
        "<inertial><mass value='1'/><inertia ixx='0.1' iyy='0.1' izz='0.1' ixy='0' ixz='0'"
        " iyz='0'/></inertial>"
    )
    links = ["<link name='l0'/>"] + [
        f"<link name='l{i}'>{inertial}</link>" for i in range(1, n + 1)
    ]
    joints = [
        f"<joint name='j{i}' type='revolute'><parent link='l{i - 1}'/><child link='l{i}'/>"
        "<axis xyz='0 0 1'/><limit lower='-1' upper='1' effort='1' velocity='1'/></joint>"
        for i in range(1, n + 1)
    ]
    return "<robot name='chain'>" + "".join(links) + "".join(joints) + "</robot>"


def test_long_chain_is_checked_without_recursion() -> None:
    """The URDF checks of a 3,000-link chain run iteratively (no RecursionError), in linear time."""
    import time

    from fracpin.robots.urdf import read_urdf

    start = time.perf_counter()
    document = read_urdf(chain_urdf(3000))
    assert len(document.moving_joints) == 3000
    assert time.perf_counter() - start < TIME_BOUND_S
