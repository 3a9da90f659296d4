//! Particle frames as Foxglove scenes, in Foxglove's well-known protobuf
//! schemas (from the `foxglove` crate): the spheres as a `foxglove.PointCloud`
//! in the bed's frame, the foot, leg and body as `foxglove.SceneUpdate` cubes,
//! and the foot's, body's and surface's frames as `foxglove.FrameTransforms`.

use foxglove::schemas::packed_element_field::NumericType;
use foxglove::schemas::{
    Color, CubePrimitive, FrameTransform, FrameTransforms, PackedElementField, PointCloud, Pose,
    Quaternion, SceneEntity, SceneUpdate, Timestamp, Vector3,
};
use foxglove::{Encode, Schema};
use granhop_bus::{FrameHeader, Sphere};

/// Channel of the spheres (`foxglove.PointCloud`).
pub const FRAMES_CHANNEL: &str = "/frames";
/// Channel of the foot, leg and body cubes (`foxglove.SceneUpdate`).
pub const ROBOT_CHANNEL: &str = "/robot";
/// Channel of the foot's and body's frames (`foxglove.FrameTransforms`).
pub const TF_CHANNEL: &str = "/tf";
/// The frame everything is placed in: the bed's box, z up.
pub const BED_FRAME: &str = "bed";
/// The foot's frame: its centre.
pub const FOOT_FRAME: &str = "foot";
/// The body's frame: the body's point mass.
pub const BODY_FRAME: &str = "body";
/// The undisturbed surface under the foot (the state's heights are above it).
pub const SURFACE_FRAME: &str = "surface";

/// The point cloud's fields, in sample order: name and byte offset (FLOAT32 each).
pub const POINT_FIELDS: [(&str, u32); 5] =
    [("x", 0), ("y", 4), ("z", 8), ("radius", 12), ("speed", 16)];
/// Bytes of one point.
pub const POINT_STRIDE: u32 = Sphere::BYTES as u32;

/// The three scene messages of one frame, encoded.
#[derive(Clone, Debug)]
pub struct SceneMessages {
    /// Sim time of the frame, ns.
    pub sim_time_ns: u64,
    /// `foxglove.PointCloud` on [`FRAMES_CHANNEL`].
    pub point_cloud: Vec<u8>,
    /// `foxglove.SceneUpdate` on [`ROBOT_CHANNEL`].
    pub robot: Vec<u8>,
    /// `foxglove.FrameTransforms` on [`TF_CHANNEL`].
    pub transforms: Vec<u8>,
}

impl SceneMessages {
    /// Channel and bytes of each message.
    pub fn by_channel(&self) -> [(&'static str, &[u8]); 3] {
        [
            (FRAMES_CHANNEL, &self.point_cloud),
            (ROBOT_CHANNEL, &self.robot),
            (TF_CHANNEL, &self.transforms),
        ]
    }
}

/// Each scene channel with its Foxglove schema.
pub fn scene_schemas() -> [(&'static str, Schema); 3] {
    let schema = |s: Option<Schema>| s.expect("Foxglove's well-known types have schemas");
    [
        (FRAMES_CHANNEL, schema(PointCloud::get_schema())),
        (ROBOT_CHANNEL, schema(SceneUpdate::get_schema())),
        (TF_CHANNEL, schema(FrameTransforms::get_schema())),
    ]
}

/// Message encoding of the scene channels.
pub fn scene_encoding() -> String {
    PointCloud::get_message_encoding()
}

/// Sim time as a Foxglove timestamp.
pub fn timestamp(sim_time_ns: u64) -> Timestamp {
    Timestamp::new(
        (sim_time_ns / 1_000_000_000) as u32,
        (sim_time_ns % 1_000_000_000) as u32,
    )
}

fn vector(v: [f64; 3]) -> Vector3 {
    Vector3 {
        x: v[0],
        y: v[1],
        z: v[2],
    }
}

fn pose_at(position: [f64; 3]) -> Pose {
    Pose {
        position: Some(vector(position)),
        orientation: Some(Quaternion {
            x: 0.0,
            y: 0.0,
            z: 0.0,
            w: 1.0,
        }),
    }
}

fn cube(position: [f64; 3], size: [f64; 3], rgb: [f64; 3]) -> CubePrimitive {
    CubePrimitive {
        pose: Some(pose_at(position)),
        size: Some(vector(size)),
        color: Some(Color {
            r: rgb[0],
            g: rgb[1],
            b: rgb[2],
            a: 1.0,
        }),
    }
}

fn encode(message: &impl Encode) -> Vec<u8> {
    let mut out = Vec::with_capacity(message.encoded_len().unwrap_or(256));
    // A Vec grows as needed: encoding into it cannot run out of room.
    let _ = message.encode(&mut out);
    out
}

/// The spheres as point-cloud bytes, [`POINT_STRIDE`] per sphere.
fn point_bytes(spheres: &[Sphere]) -> Vec<u8> {
    let mut data = Vec::with_capacity(spheres.len() * POINT_STRIDE as usize);
    for s in spheres {
        data.extend_from_slice(&s.to_le_bytes());
    }
    data
}

/// The body drawn as a flat box as wide as the foot (it is a point mass), and
/// the leg as a rod a sixth of the foot's width from the foot's top to the body.
fn robot_entities(h: &FrameHeader) -> Vec<SceneEntity> {
    let [w, l, t] = h.foot_size_m;
    let foot_top = h.foot_center_m[2] + t / 2.0;
    let body_z = h.body_center_m[2];
    let leg_len = (body_z - foot_top).max(0.0);
    let leg_w = w / 6.0;
    let entity = |id: &str, frame: &str, cubes| SceneEntity {
        timestamp: Some(timestamp(h.sim_time_ns)),
        frame_id: frame.to_owned(),
        id: id.to_owned(),
        frame_locked: true,
        cubes,
        ..SceneEntity::default()
    };
    vec![
        entity(
            "foot",
            FOOT_FRAME,
            vec![cube([0.0; 3], [w, l, t], [0.55, 0.6, 0.68])],
        ),
        entity(
            "body",
            BODY_FRAME,
            vec![cube([0.0; 3], [w, l, w / 2.0], [0.93, 0.49, 0.13])],
        ),
        entity(
            "leg",
            BED_FRAME,
            vec![cube(
                [
                    h.foot_center_m[0],
                    h.foot_center_m[1],
                    foot_top + leg_len / 2.0,
                ],
                [leg_w, leg_w, leg_len],
                [0.2, 0.2, 0.25],
            )],
        ),
    ]
}

/// The scene messages of one frame.
pub fn scene_messages(h: &FrameHeader, spheres: &[Sphere]) -> SceneMessages {
    let stamp = Some(timestamp(h.sim_time_ns));
    let cloud = PointCloud {
        timestamp: stamp,
        frame_id: BED_FRAME.to_owned(),
        pose: Some(pose_at([0.0; 3])),
        point_stride: POINT_STRIDE,
        fields: POINT_FIELDS
            .iter()
            .map(|&(name, offset)| PackedElementField {
                name: name.to_owned(),
                offset,
                r#type: NumericType::Float32 as i32,
            })
            .collect(),
        data: point_bytes(spheres).into(),
    };
    let transform = |child: &str, at: [f64; 3]| FrameTransform {
        timestamp: stamp,
        parent_frame_id: BED_FRAME.to_owned(),
        child_frame_id: child.to_owned(),
        translation: Some(vector(at)),
        rotation: pose_at(at).orientation,
    };
    let transforms = FrameTransforms {
        transforms: vec![
            transform(FOOT_FRAME, h.foot_center_m),
            transform(BODY_FRAME, h.body_center_m),
            transform(
                SURFACE_FRAME,
                [h.foot_center_m[0], h.foot_center_m[1], h.surface_z_m],
            ),
        ],
    };
    let robot = SceneUpdate {
        deletions: Vec::new(),
        entities: robot_entities(h),
    };
    SceneMessages {
        sim_time_ns: h.sim_time_ns,
        point_cloud: encode(&cloud),
        robot: encode(&robot),
        transforms: encode(&transforms),
    }
}
