//! Reading particle frames back from a recording's Foxglove scene channels
//! ([`crate::scene`]): each frame's point cloud, with the foot's and body's
//! places from its transforms and the foot's size from its cube.

use crate::reader::{for_each_record, ReadError};
use crate::scene::{
    BODY_FRAME, FOOT_FRAME, FRAMES_CHANNEL, POINT_FIELDS, POINT_STRIDE, ROBOT_CHANNEL,
    SURFACE_FRAME, TF_CHANNEL,
};
use foxglove::schemas::{FrameTransforms, PointCloud, SceneUpdate};
use foxglove::Decode;
use granhop_bus::Sphere;
use mcap::records::Record;
use std::collections::HashMap;
use std::path::Path;

/// One recorded particle frame.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SceneFrame {
    /// Sim time, ns.
    pub sim_time_ns: u64,
    /// The spheres, in the bed's frame.
    pub spheres: Vec<Sphere>,
    /// Foot centre, m.
    pub foot_center_m: [f64; 3],
    /// Foot box size, m.
    pub foot_size_m: [f64; 3],
    /// Body centre, m.
    pub body_center_m: [f64; 3],
    /// Height of the undisturbed surface, m.
    pub surface_z_m: f64,
}

#[derive(Clone, Copy, PartialEq)]
enum SceneChannel {
    Frames,
    Robot,
    Transforms,
}

fn damaged(path: &Path, channel: &str, detail: impl ToString) -> ReadError {
    ReadError::Message {
        path: path.to_owned(),
        topic: channel.to_owned(),
        index: 0,
        type_name: "foxglove scene message",
        detail: detail.to_string(),
    }
}

/// The spheres of a point cloud written by [`crate::scene::scene_messages`].
fn spheres(path: &Path, cloud: &PointCloud) -> Result<Vec<Sphere>, ReadError> {
    let layout: Vec<(&str, u32)> = cloud
        .fields
        .iter()
        .map(|f| (f.name.as_str(), f.offset))
        .collect();
    if cloud.point_stride != POINT_STRIDE || layout != POINT_FIELDS {
        return Err(damaged(
            path,
            FRAMES_CHANNEL,
            format!("point layout {layout:?} with stride {}", cloud.point_stride),
        ));
    }
    let data = &cloud.data;
    if data.len() % POINT_STRIDE as usize != 0 {
        return Err(damaged(path, FRAMES_CHANNEL, "a partial point"));
    }
    Ok(data
        .chunks_exact(POINT_STRIDE as usize)
        .map(Sphere::from_le_bytes)
        .collect())
}

/// Hands every complete frame of the recording at `path` to `visit`, in
/// order, until it returns false. A file cut off by a killed recorder is read
/// up to its last complete chunk.
pub fn for_each_frame(
    path: &Path,
    mut visit: impl FnMut(SceneFrame) -> Result<bool, ReadError>,
) -> Result<(), ReadError> {
    let mut channels = HashMap::new();
    let mut pending: Option<SceneFrame> = None;
    for_each_record(path, |record| {
        match record {
            Record::Channel(c) => {
                let kind = match c.topic.as_str() {
                    FRAMES_CHANNEL => Some(SceneChannel::Frames),
                    ROBOT_CHANNEL => Some(SceneChannel::Robot),
                    TF_CHANNEL => Some(SceneChannel::Transforms),
                    _ => None,
                };
                if let Some(kind) = kind {
                    channels.insert(c.id, kind);
                }
            }
            Record::Message { header, data } => match channels.get(&header.channel_id) {
                Some(SceneChannel::Frames) => {
                    let cloud = PointCloud::decode(&data[..])
                        .map_err(|e| damaged(path, FRAMES_CHANNEL, e))?;
                    pending = Some(SceneFrame {
                        sim_time_ns: header.log_time,
                        spheres: spheres(path, &cloud)?,
                        ..SceneFrame::default()
                    });
                }
                Some(SceneChannel::Robot) => {
                    let update = SceneUpdate::decode(&data[..])
                        .map_err(|e| damaged(path, ROBOT_CHANNEL, e))?;
                    let foot = update.entities.iter().find(|e| e.frame_id == FOOT_FRAME);
                    let size = foot.and_then(|e| e.cubes.first()).and_then(|c| c.size);
                    if let (Some(frame), Some(s)) = (pending.as_mut(), size) {
                        frame.foot_size_m = [s.x, s.y, s.z];
                    }
                }
                Some(SceneChannel::Transforms) => {
                    let tf = FrameTransforms::decode(&data[..])
                        .map_err(|e| damaged(path, TF_CHANNEL, e))?;
                    if let Some(mut frame) = pending.take() {
                        for t in &tf.transforms {
                            let at = t.translation.map_or([0.0; 3], |v| [v.x, v.y, v.z]);
                            match t.child_frame_id.as_str() {
                                FOOT_FRAME => frame.foot_center_m = at,
                                BODY_FRAME => frame.body_center_m = at,
                                SURFACE_FRAME => frame.surface_z_m = at[2],
                                _ => {}
                            }
                        }
                        // The transforms are a frame's last message.
                        return visit(frame);
                    }
                }
                None => {}
            },
            _ => {}
        }
        Ok(true)
    })?;
    Ok(())
}
