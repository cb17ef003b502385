//! What sag-ros does without ROS: message conversions, the command stream,
//! dead reckoning of the base, and the assembly of `openni_tracker`'s TF
//! frames into skeletons in the world.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::time::{Duration, Instant};

use glam::{DQuat, DVec3};
use sag_hal::BaseVelocity;
use sag_kinematics::{BasePose, Pose};
use sag_ros::convert::{
    OPENNI_FRAMES, POSITION_MODE, Sides, arm_state, arm_states, base_pose_of, command_of,
    integrate_base, joint_command, joint_state_msg, pose2d, skeleton_from_openni, twist,
    velocity_of,
};
use sag_ros::msg::{geometry_msgs, sensor_msgs, std_msgs, tf2_msgs};
use sag_ros::{Assembler, CommandStream, RosSettings, baxter_head_camera, openni_frame_names};
use sag_skeleton::{Joint, Tracking};

fn names(side: &str) -> Vec<String> {
    ["s0", "s1", "e0", "e1", "w0", "w1", "w2"]
        .iter()
        .map(|j| format!("{side}_{j}"))
        .collect()
}

#[test]
fn a_joint_command_is_position_mode_with_the_names_given() {
    let c = joint_command(&names("left"), &[0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7]);
    assert_eq!(c.mode, POSITION_MODE);
    assert_eq!(POSITION_MODE, 1);
    assert_eq!(c.names, names("left"));
    assert_eq!(c.command, vec![0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7]);
}

#[test]
fn what_lock_step_sends_comes_back_bit_for_bit() {
    // Values with every bit of the mantissa in use.
    let v = BaseVelocity {
        vx: 0.1 + 1e-17,
        vy: -std::f64::consts::FRAC_1_SQRT_2,
        wz: std::f64::consts::PI / 7.0,
    };
    assert_eq!(velocity_of(&twist(v)), v);
    let t = twist(v);
    assert_eq!((t.linear.x, t.linear.y, t.angular.z), (v.vx, v.vy, v.wz));
    let p = BasePose {
        x: 1.0 / 3.0,
        y: -2.0 / 7.0,
        yaw: -3.0,
    };
    assert_eq!(base_pose_of(&pose2d(p)), p);
    assert_eq!(pose2d(p).theta, p.yaw);
    // Both arms through one joint state, positions and velocities.
    let arms = [0.0, 1.0].map(|k| sag_hal::ArmState {
        names: names(if k == 0.0 { "left" } else { "right" }),
        position: (0..7).map(|i| k + i as f64 / 9.0).collect(),
        velocity: (0..7).map(|i| -(k + i as f64) / 11.0).collect(),
    });
    let msg = joint_state_msg(&arms);
    assert_eq!(msg.name.len(), 14);
    let back = arm_states(&msg, [&names("left"), &names("right")], "/t").unwrap();
    assert_eq!(back, arms);
    // A command received is the command sent, for the arm of its topic.
    let q = [0.1, -0.2, 0.3, 1.0 / 3.0, 0.5, -0.6, 0.7];
    let c = command_of(
        &joint_command(&names("right"), &q),
        sag_hal::ArmSide::Right,
        "/r",
    )
    .unwrap();
    assert_eq!(c.arm, sag_hal::ArmSide::Right);
    assert_eq!(c.names, names("right"));
    assert_eq!(c.positions, q.to_vec());
    // Only position mode, and names paired with values.
    let mut bad = joint_command(&names("left"), &q);
    bad.mode = 2;
    let e = command_of(&bad, sag_hal::ArmSide::Left, "/l")
        .unwrap_err()
        .to_string();
    assert!(e.contains("/l") && e.contains("mode 2"), "{e}");
    let mut bad = joint_command(&names("left"), &q);
    bad.command.pop();
    let e = command_of(&bad, sag_hal::ArmSide::Left, "/l")
        .unwrap_err()
        .to_string();
    assert!(e.contains("7 names but 6 values"), "{e}");
}

#[test]
fn an_arm_is_read_by_name_from_joint_states_in_any_order() {
    let mut all: Vec<String> = names("right");
    all.extend(names("left"));
    all.insert(3, "head_pan".into());
    let msg = sensor_msgs::JointState {
        name: all.clone(),
        position: (0..all.len()).map(|i| i as f64 * 0.1).collect(),
        velocity: Vec::new(),
        ..Default::default()
    };
    let left = arm_state(&msg, &names("left"), "/robot/joint_states").unwrap();
    for (n, p) in left.names.iter().zip(&left.position) {
        let i = all.iter().position(|m| m == n).unwrap();
        assert_eq!(*p, i as f64 * 0.1, "{n}");
    }
    assert_eq!(left.velocity, vec![0.0; 7], "no velocities: zeros");
    let mut short = msg.clone();
    short.name.retain(|n| n != "left_e1");
    short.position.truncate(short.name.len());
    let e = arm_state(&short, &names("left"), "/robot/joint_states").unwrap_err();
    let text = e.to_string();
    assert!(
        text.contains("left_e1") && text.contains("/robot/joint_states"),
        "{text}"
    );
    let mut bad = msg;
    let i = bad.name.iter().position(|n| n == "left_s1").unwrap();
    bad.position[i] = f64::NAN;
    let text = arm_state(&bad, &names("left"), "/t")
        .unwrap_err()
        .to_string();
    assert!(
        text.contains("left_s1") && text.contains("non-finite"),
        "{text}"
    );
}

#[test]
fn the_stream_reaches_each_target_as_the_next_is_due_and_holds_it() {
    let mut s = CommandStream::new(vec!["a".into(), "b".into()], 0.01, 0.5);
    assert_eq!(s.at(0.0), None, "nothing before the first target");
    // The first target: reached over one command period from where the arm is.
    s.command(1.0, &[1.0, -1.0], &[0.0, 0.0]);
    assert_eq!(s.at(1.0).unwrap(), vec![0.0, 0.0]);
    let mid = s.at(1.005).unwrap();
    assert!(
        (mid[0] - 0.5).abs() < 1e-9 && (mid[1] + 0.5).abs() < 1e-9,
        "{mid:?}"
    );
    assert_eq!(s.at(1.01).unwrap(), vec![1.0, -1.0]);
    assert_eq!(s.at(5.0).unwrap(), vec![1.0, -1.0], "held");
    // Targets 0.2 s apart: each reached over 0.2 s from where the stream was.
    s.command(1.2, &[2.0, -1.0], &[9.0, 9.0]);
    let q = s.at(1.3).unwrap();
    assert!((q[0] - 1.5).abs() < 1e-9, "{q:?}");
    // A new target half-way: the line starts where the stream is.
    s.command(1.3, &[1.5, 0.0], &[9.0, 9.0]);
    let q = s.at(1.35).unwrap();
    assert!(
        (q[0] - 1.5).abs() < 1e-9 && (q[1] + 0.5).abs() < 1e-9,
        "{q:?}"
    );
    // After a long pause the span is capped.
    s.command(10.0, &[0.0, 0.0], &[9.0, 9.0]);
    assert_eq!(s.at(10.5).unwrap(), vec![0.0, 0.0]);
    // Wrong lengths and non-finite targets are ignored.
    s.command(11.0, &[1.0], &[0.0]);
    s.command(11.0, &[f64::NAN, 0.0], &[0.0, 0.0]);
    assert_eq!(s.at(12.0).unwrap(), vec![0.0, 0.0]);
    s.hold(12.0, &[0.3, 0.4]);
    assert_eq!(s.at(12.0).unwrap(), vec![0.3, 0.4]);
    s.clear();
    assert_eq!(s.at(13.0), None);
}

#[test]
fn dead_reckoning_follows_a_constant_twist_exactly() {
    let start = BasePose {
        x: 1.0,
        y: 2.0,
        yaw: 0.3,
    };
    // A circle: 0.5 m/s forward, 0.5 rad/s: radius 1 m.
    let v = BaseVelocity {
        vx: 0.5,
        vy: 0.0,
        wz: 0.5,
    };
    let mut p = start;
    for _ in 0..1000 {
        p = integrate_base(p, v, 0.001 * std::f64::consts::PI * 4.0);
    }
    // 4 pi seconds at 0.5 rad/s: a full turn, back at the start.
    assert!(
        (p.x - start.x).abs() < 1e-9 && (p.y - start.y).abs() < 1e-9,
        "{p:?}"
    );
    assert!(sag_dist::angle_diff(p.yaw, start.yaw).abs() < 1e-9);
    // Half a turn: on the far side of the circle, 2 m to the left.
    let half = integrate_base(start, v, 2.0 * std::f64::consts::PI);
    let left = DVec3::new(-start.yaw.sin(), start.yaw.cos(), 0.0) * 2.0;
    assert!((half.x - (start.x + left.x)).abs() < 1e-9, "{half:?}");
    assert!((half.y - (start.y + left.y)).abs() < 1e-9, "{half:?}");
    // Sideways in the base's frame.
    let side = integrate_base(
        start,
        BaseVelocity {
            vx: 0.0,
            vy: 1.0,
            wz: 0.0,
        },
        1.0,
    );
    assert!((side.x - (start.x - start.yaw.sin())).abs() < 1e-12);
    assert!((side.y - (start.y + start.yaw.cos())).abs() < 1e-12);
}

/// A person 2 m in front of a camera looking along +x (ROS convention), facing
/// it: their own left is the camera's right (-y).
fn person_facing_camera(distance: f64, mirrored: bool) -> [DVec3; 15] {
    let side = if mirrored { -1.0 } else { 1.0 };
    let at = |name: &str| -> DVec3 {
        let (y, z) = match name {
            "head" => (0.0, 0.6),
            "neck" => (0.0, 0.45),
            "torso" => (0.0, 0.2),
            "left_shoulder" => (-0.2, 0.45),
            "left_elbow" => (-0.25, 0.2),
            "left_hand" => (-0.25, -0.05),
            "right_shoulder" => (0.2, 0.45),
            "right_elbow" => (0.25, 0.2),
            "right_hand" => (0.25, -0.05),
            "left_hip" => (-0.1, -0.1),
            "left_knee" => (-0.1, -0.5),
            "left_foot" => (-0.1, -0.9),
            "right_hip" => (0.1, -0.1),
            "right_knee" => (0.1, -0.5),
            "right_foot" => (0.1, -0.9),
            _ => panic!("{name}"),
        };
        DVec3::new(distance, side * y, z)
    };
    OPENNI_FRAMES.map(|(n, _)| at(n))
}

fn tf(user: u32, frames: &[DVec3; 15], secs: i32, camera: &str) -> tf2_msgs::TFMessage {
    tf2_msgs::TFMessage {
        transforms: openni_frame_names(user)
            .into_iter()
            .zip(frames)
            .map(|(child, p)| geometry_msgs::TransformStamped {
                header: std_msgs::Header {
                    seq: 0,
                    stamp: roslibrust::codegen::integral_types::Time { secs, nsecs: 0 },
                    frame_id: camera.into(),
                },
                child_frame_id: child,
                transform: geometry_msgs::Transform {
                    translation: geometry_msgs::Vector3 {
                        x: p.x,
                        y: p.y,
                        z: p.z,
                    },
                    rotation: geometry_msgs::Quaternion {
                        x: 0.0,
                        y: 0.0,
                        z: 0.0,
                        w: 1.0,
                    },
                },
            })
            .collect(),
    }
}

#[test]
fn a_person_facing_the_camera_is_placed_in_the_world_with_their_own_left() {
    // The camera 1 m up at the world origin, turned to look along +y.
    let camera = Pose {
        rotation: DQuat::from_rotation_z(std::f64::consts::FRAC_PI_2),
        translation: DVec3::new(0.0, 0.0, 1.0),
    };
    for mirrored in [false, true] {
        let frames = person_facing_camera(2.0, mirrored);
        let swap = sag_ros::convert::sides_swapped(&frames);
        assert_eq!(swap, mirrored);
        let sk = skeleton_from_openni(&frames, &camera, swap);
        let p = |j: Joint| sk.joint(j).position;
        // 2 m along +y, the head 1.6 m up.
        assert!((p(Joint::Head) - DVec3::new(0.0, 2.0, 1.6)).length() < 1e-12);
        // Facing the camera (-y): their left is world +x... seen from the
        // camera looking along +y, its right is +x.
        assert!(
            p(Joint::ShoulderLeft).x > 0.1,
            "{mirrored}: {:?}",
            p(Joint::ShoulderLeft)
        );
        assert!(p(Joint::ShoulderRight).x < -0.1);
        assert!(p(Joint::HandLeft).x > 0.1);
        assert_eq!(sk.joint(Joint::HandLeft).tracking, Tracking::Tracked);
        // Filled in: the spine base between the hips, wrists at the hands.
        assert!((p(Joint::SpineBase) - DVec3::new(0.0, 2.0, 0.9)).length() < 1e-12);
        assert_eq!(p(Joint::WristLeft), p(Joint::HandLeft));
        assert_eq!(sk.joint(Joint::SpineBase).tracking, Tracking::Inferred);
        assert_eq!(sk.joint(Joint::HandTipLeft).tracking, Tracking::Missing);
    }
}

#[test]
fn frames_become_a_skeleton_once_all_fifteen_of_one_stamp_are_in_and_the_nearest_user_wins() {
    let cam = "openni_depth_frame";
    let mut a = Assembler::default();
    let t0 = Instant::now();
    let far = person_facing_camera(3.0, false);
    let near = person_facing_camera(1.5, false);
    // User 1 far, complete; user 2 near, one frame short.
    a.add(&tf(1, &far, 1, cam), cam, t0);
    let mut partial = tf(2, &near, 1, cam);
    partial.transforms.pop();
    a.add(&partial, cam, t0);
    let (_, f, _) = a.next(t0, 1.0, Sides::Auto).expect("user 1 is complete");
    assert_eq!(f[0], far[0]);
    assert!(a.next(t0, 1.0, Sides::Auto).is_none());
    // The missing frame of another stamp does not complete the old one.
    let mut rest = tf(2, &near, 2, cam);
    rest.transforms.drain(..14);
    a.add(&rest, cam, t0);
    assert!(a.next(t0, 1.0, Sides::Auto).is_none());
    // Transforms relative to another frame are not the tracker's.
    a.add(&tf(2, &near, 3, "map"), cam, t0);
    assert!(a.next(t0, 1.0, Sides::Auto).is_none());
    // Both complete: the nearer one is delivered, the other dropped.
    let t1 = t0 + Duration::from_millis(30);
    a.add(&tf(1, &far, 4, cam), cam, t1);
    a.add(&tf(2, &near, 4, cam), cam, t1);
    let (_, f, _) = a.next(t1, 1.0, Sides::Auto).unwrap();
    assert_eq!(f[0], near[0]);
    assert!(a.next(t1, 1.0, Sides::Auto).is_none());
    // Once the near one is gone for longer than the timeout, the far one.
    let t2 = t1 + Duration::from_secs(2);
    a.add(&tf(1, &far, 5, cam), cam, t2);
    let (_, f, _) = a.next(t2, 1.0, Sides::Auto).unwrap();
    assert_eq!(f[0], far[0]);
    // Fixed sides are obeyed.
    a.add(&tf(1, &far, 6, cam), cam, t2);
    assert!(a.next(t2, 1.0, Sides::Swapped).unwrap().2);
}

#[test]
fn the_default_camera_is_baxters_head_camera_and_bad_settings_are_refused() {
    let c = baxter_head_camera();
    // About 1.7 m above the floor, in front of the torso, looking forward
    // and a little down.
    assert!((c.translation.z - 1.68).abs() < 0.01, "{c:?}");
    assert!(c.translation.x > 0.1 && c.translation.x < 0.25);
    let forward = c.rotation * DVec3::X;
    assert!(
        forward.x > 0.95 && forward.z < -0.1 && forward.z > -0.25,
        "{forward:?}"
    );
    let s = RosSettings::default();
    assert!(s.validate().is_ok());
    assert!(s.command_rate >= 100.0);
    let mut slow = s.clone();
    slow.command_rate = 50.0;
    let e = slow.validate().unwrap_err().to_string();
    assert!(e.contains("command_rate"), "{e}");
    let mut bad = s;
    bad.master_uri = "localhost:11311".into();
    assert!(bad.validate().is_err());
}
