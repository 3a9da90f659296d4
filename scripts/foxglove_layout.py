#!/usr/bin/env python3
"""Writes docs/foxglove_layout.json, the Foxglove layout for granhop runs.

Usage: scripts/foxglove_layout.py [OUT]   (default docs/foxglove_layout.json)

Built with the Foxglove SDK's layout classes (`pip install foxglove-sdk`), so
the file is in the format Foxglove imports (Layouts → Import from file):

- left: the 3D panel in the bed's frame, following the foot: the spheres of
  /frames as 6 mm cubes coloured by speed (turbo, 0 to 0.3 m/s), the foot,
  leg and body of /robot;
- right, top to bottom: CoM height (/com) with body and foot heights
  (/state); CoM velocity (/com) with the foot's; the motor force and its
  feedforward and feedback parts (/command) with the ground force (/state).
"""

import sys
from pathlib import Path

import foxglove.layouts as fl


def series(path: str, label: str) -> fl.PlotSeries:
    return fl.PlotSeries(value=path, label=label, enabled=True, timestamp_method="receiveTime")


def plot(*paths: fl.PlotSeries, y_label: str) -> fl.PlotPanel:
    return fl.PlotPanel(config=fl.PlotConfig(paths=list(paths), show_legend=True, y_axis_label=y_label))


def layout() -> fl.Layout:
    three_d = fl.ThreeDeePanel(
        config=fl.ThreeDeeConfig(
            follow_tf="foot",
            follow_mode="follow-position",
            camera_state=fl.ThreeDeeCameraState(distance=0.45, perspective=True, phi=75.0, theta_offset=30.0),
            topics={
                "/frames": fl.BaseRendererPointCloudTopicSettings(
                    visible=True,
                    point_shape="cube",
                    cube_size=0.006,
                    color_mode="colormap",
                    color_field="speed",
                    color_map="turbo",
                    min_value=0.0,
                    max_value=0.3,
                ),
                "/robot": fl.BaseRendererSceneUpdateTopicSettings(visible=True),
            },
        )
    )
    heights = plot(
        series("/com.com_height_m", "CoM height (m)"),
        series("/state.body_height_m", "body height (m)"),
        series("/state.foot_height_m", "foot height (m)"),
        y_label="height above the surface (m)",
    )
    velocities = plot(
        series("/com.com_velocity_mps", "CoM velocity (m/s)"),
        series("/state.foot_velocity_mps", "foot velocity (m/s)"),
        y_label="velocity (m/s)",
    )
    forces = plot(
        series("/command.force_n", "motor force (N)"),
        series("/command.feedforward_n", "feedforward (N)"),
        series("/command.feedback_n", "feedback (N)"),
        series("/state.ground_force_n", "ground force (N)"),
        y_label="force (N)",
    )
    plots = fl.SplitContainer(
        direction="column",
        items=[fl.SplitItem(proportion=1.0, content=p) for p in (heights, velocities, forces)],
    )
    return fl.Layout(
        content=fl.SplitContainer(
            direction="row",
            items=[fl.SplitItem(proportion=3.0, content=three_d), fl.SplitItem(proportion=2.0, content=plots)],
        )
    )


def main() -> int:
    out = Path(sys.argv[1] if len(sys.argv) > 1 else "docs/foxglove_layout.json")
    out.write_text(layout().to_json() + "\n")
    print(out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
