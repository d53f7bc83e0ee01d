"""Parameters of the shoe-fitting assistant (seed 002) with the paper's defaults.

Frames: the *robot frame* is the WAM base frame (the paper's reference frame for every position); the
world frame has the floor at ``z = 0`` and the WAM base at :attr:`SceneConfig.robot_base_z_m`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from dressbot.core.errors import ConfigError
from dressbot.hri.grammar import COLORS


@dataclass(frozen=True)
class DeliveryConfig:
    """Delivery pose (§II-C7, eqs. (4)-(7)) and its adjustment limits (§III-B).

    Attributes:
        d_xy_m: distance of the gripper from the ankle in the xy plane along the knee->ankle axis [m] (0.4).
        d_z_m: height of the gripper above the ankle [m] (0.5).
        d_xy_limits_m: safety limits of the adjusted d_xy [m] ((0.2, 0.6)).
        d_z_limits_m: safety limits of the adjusted d_z [m] ((0, 0.5)).
        adjust_speed_m_s: end-effector speed while the user says "move {direction}" [m/s] (chosen).
    """

    d_xy_m: float = 0.4
    d_z_m: float = 0.5
    d_xy_limits_m: tuple[float, float] = (0.2, 0.6)
    d_z_limits_m: tuple[float, float] = (0.0, 0.5)
    adjust_speed_m_s: float = 0.05

    def validate(self) -> None:
        lo, hi = self.d_xy_limits_m
        zlo, zhi = self.d_z_limits_m
        if not (0 <= lo < hi and zlo < zhi):
            raise ConfigError("delivery limits: expected low < high")
        if not (lo <= self.d_xy_m <= hi and zlo <= self.d_z_m <= zhi):
            raise ConfigError(f"delivery: d_xy={self.d_xy_m}, d_z={self.d_z_m} outside the safety limits")
        if self.adjust_speed_m_s <= 0:
            raise ConfigError("delivery.adjust_speed_m_s: expected > 0")


@dataclass(frozen=True)
class SceneConfig:
    """Geometry of the scene (§II-C6, §IV-A), robot frame unless named ``world``.

    Attributes:
        robot_base_z_m: WAM base height above the floor [m] (chosen: a 0.6 m stand).
        platform_h_m: height h of the shoe platform surface in the robot frame [m] (chosen).
        platform_center_xy_m: platform centre in the robot frame [m] (chosen: under Kinect 1's view centre).
        shoe_spacing_m: distance between neighbouring shoes [m] (paper: 0.2).
        colors: shoe order along +y (blue, red, green, yellow: the calibration order of Algorithm 1).
        ribbon_size_m: ribbon width x length [m] (paper: 0.03 x 0.17).
        marker_size_m: marker width x length [m] (paper: 0.03 x 0.06).
        ribbon_height_m: ribbon top above the platform (the shoe's height, the ribbon lies on top) [m].
        user_seat_world_m: floor point under the seat front of the user [m] (chosen, see docs/shoe.md).
        user_yaw_rad: user heading (pi: facing -x, towards the robot).
        kinect2_pos_m: Kinect 2 position in the robot frame [m] (paper: (2.03, 0.57, 0.53)).
    """

    robot_base_z_m: float = 0.6
    platform_h_m: float = -0.3
    platform_center_xy_m: tuple[float, float] = (0.58, 0.2)
    shoe_spacing_m: float = 0.2
    colors: tuple[str, ...] = COLORS
    ribbon_size_m: tuple[float, float] = (0.03, 0.17)
    marker_size_m: tuple[float, float] = (0.03, 0.06)
    ribbon_height_m: float = 0.09
    user_seat_world_m: tuple[float, float] = (1.05, -0.5)
    user_yaw_rad: float = 3.141592653589793
    kinect2_pos_m: tuple[float, float, float] = (2.03, 0.57, 0.53)

    def shoe_positions(self) -> dict[str, tuple[float, float, float]]:
        """Marker centres (the grasp points) in the robot frame [m], colour -> (x, y, z)."""
        cx, cy = self.platform_center_xy_m
        n = len(self.colors)
        z = self.platform_h_m + self.ribbon_height_m
        return {c: (cx, cy + (i - (n - 1) / 2) * self.shoe_spacing_m, z) for i, c in enumerate(self.colors)}


@dataclass(frozen=True)
class MotionConfig:
    """Robot motion (§II-C7): home pose, approach through directional points, speeds.

    Attributes:
        home_m: home position of the gripper tip in the robot frame [m] (chosen; Fig. 5).
        approach_height_m: directional points above the marker before descending [m] (chosen).
        speed_m_s: Cartesian speed of the tip in compliant mode [m/s] (chosen).
        grasp_time_s: closing/opening the four-finger gripper [s] (chosen).
        release_clearance_m: a shoe put back is let go this far above where it was picked up [m]
            (chosen, docs/shoe.md sixth session): it drops onto the platform, so the arm never presses a
            rigidly held shoe into it.
        place_speed_rad_s: peak joint speed of the put-back's descent from its approach point to the
            release point [rad/s] (chosen: the MuJoCo WAM's joint moves end up to 18 mm below their goal
            at the approach speed, 1.2 mm at this one; docs/shoe.md sixth session).
        home_seed_rad: WAM joints the IK of the home pose starts from [rad] (chosen: the home
            configuration the MuJoCo WAM used before the robot protocol, every joint >= 0.23 rad inside
            its limits; from the description's home, elbow at its limit, the IK lands 0.09 rad from the
            base joint's limit, where the approach solutions run into the limits).
    """

    home_m: tuple[float, float, float] = (0.45, -0.1, 0.25)
    approach_height_m: float = 0.15
    speed_m_s: float = 0.25
    grasp_time_s: float = 1.0
    release_clearance_m: float = 0.01
    place_speed_rad_s: float = 0.2
    home_seed_rad: tuple[float, ...] = (0.632, 0.594, -1.523, 1.823, -2.53, -1.336, -1.043)


@dataclass(frozen=True)
class AssistConfig:
    """Everything the assistant needs.

    Attributes:
        scene: scene geometry.
        delivery: delivery pose and adjustment.
        motion: robot motion.
        skeleton_rate_hz: Kinect 2 skeleton rate [Hz] (paper: 10).
        posture_threshold_m: posture criterion [m] (paper: 0.05).
        confirm_motion: read back pick, delivery, move and release commands and execute them only on
            "yes" (issue 15; not in the paper, whose study ran without it: the study turns it off).
    """

    scene: SceneConfig = field(default_factory=SceneConfig)
    delivery: DeliveryConfig = field(default_factory=DeliveryConfig)
    motion: MotionConfig = field(default_factory=MotionConfig)
    skeleton_rate_hz: float = 10.0
    posture_threshold_m: float = 0.05
    confirm_motion: bool = True
