"""The meshcat view and the HTML export of a run.

Simulates the paper's arm for a short while, then shows it in meshcat: the
actual motion, with the desired motion as a translucent ghost. The same
scene is written as one HTML file that opens in any browser with no server.
With ``FRACPIN_NO_BROWSER=1`` no server is started and nothing waits: only
the HTML file is written.

Run:  python examples/meshcat_view.py          (then open example_output/paper_arm.html)
"""

import contextlib
import os
from pathlib import Path

import fracpin as fp
from fracpin.studies import paper

duration = float(os.environ.get("FRACPIN_EXAMPLE_DURATION", "3"))
out = Path(os.environ.get("FRACPIN_EXAMPLE_OUT", "example_output"))
browser = os.environ.get("FRACPIN_NO_BROWSER", "") in ("", "0")

robot = fp.load_robot("planar_2link")
controller = fp.CompositeAdaptiveController(
    robot, paper.LAMBDA, paper.KD, paper.GAMMA, paper.LAM_F, alpha=0.8, dt=2e-4,
    parametrization=paper.paper_parametrization(robot), theta0=paper.THETA0,
)  # fmt: skip
trajectory = fp.trajectories.Cosine(paper.TRAJECTORY_AMPLITUDE, paper.TRAJECTORY_FREQUENCY)
result = fp.simulate(robot, controller, trajectory, duration=duration, dt=2e-4)

try:  # a viewer that cannot start or reach its server raises ViewerError: go on without it
    viewer = fp.viz.MeshcatViewer(robot, open=browser, server=browser)
except fp.ViewerError as error:
    print(f"no live view ({error}); writing the HTML file only")
    viewer, browser = fp.viz.MeshcatViewer(robot, server=False), False

with viewer:  # closing the viewer stops its server
    seconds = viewer.play(result, speed=0.5)  # half speed: the early transient is visible
    html = viewer.to_html(out / "paper_arm.html")
    print(f"wrote {html} ({html.stat().st_size / 1e6:.1f} MB, {seconds:.1f} s of animation)")
    if browser:
        print(f"meshcat: {viewer.url}")
        with contextlib.suppress(EOFError, KeyboardInterrupt):
            input("press Enter (or Ctrl-C) to stop the meshcat server ")
