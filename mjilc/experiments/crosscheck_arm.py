"""Former module of the arm's cross-check, kept so that its imports keep working: everything is in
`mjilc.experiments.crosscheck` (the arm's cases beside the single joint's; docs/arm.md)."""

from __future__ import annotations

from ..arm_control import rotation_angle, start_pose
from .crosscheck import (CLOSED_LOOP_FRICTION, CLOSED_LOOP_FRICTIONLESS, FK_TOL, MOTION_DURATION, MOTION_TOL,
                         ORDER_TOL, REST_TOL, RIGID_TOL, SAMPLE_TIME, T_QUARTER, Case, check_poses,
                         closed_loop_cases, closed_loop_gaps, creep_cases, creep_velocity, holding_torque_case,
                         link1_mass_case, motion_amplitudes, motion_cases, motion_torques, mujoco_motion,
                         reference_motion, rest_case, rigid_body_cases, run_crosscheck_arm, tool_frame_cases)
from .crosscheck import format_arm_table as format_table

__all__ = ["CLOSED_LOOP_FRICTION", "CLOSED_LOOP_FRICTIONLESS", "Case", "FK_TOL", "MOTION_DURATION", "MOTION_TOL",
           "ORDER_TOL", "REST_TOL", "RIGID_TOL", "SAMPLE_TIME", "T_QUARTER", "check_poses", "closed_loop_cases",
           "closed_loop_gaps", "creep_cases", "creep_velocity", "format_table", "holding_torque_case",
           "link1_mass_case", "motion_amplitudes", "motion_cases", "motion_torques", "mujoco_motion",
           "reference_motion", "rest_case", "rigid_body_cases", "rotation_angle", "run_crosscheck_arm",
           "start_pose", "tool_frame_cases"]
