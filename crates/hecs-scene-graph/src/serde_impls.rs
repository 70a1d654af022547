//! `Serialize` / `Deserialize` for the components whose fields are not
//! plain data (the `serde` feature; docs/GUIDE.md, "Saving a world with
//! serde"). The plain ones derive theirs where they are defined.
//!
//! - [`Parent`] and [`AttachedTo`] are written as the entity they name; a
//!   restored one gets a fresh link stamp, so that every cache sees a new
//!   link.
//! - [`Aabb`] and [`AutoTrack`] are read through the checks their
//!   constructors make: a box with `min > max` or a non-finite corner, a
//!   zero or non-finite direction, is an error naming the value.

use crate::{Aabb, AttachedTo, AutoTrack, Parent};
use glam::Vec3;
use hecs::Entity;
use serde::{Deserialize, Deserializer, Serialize, Serializer};

impl Serialize for Parent {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        self.get().serialize(serializer)
    }
}

impl<'de> Deserialize<'de> for Parent {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        Entity::deserialize(deserializer).map(Self::link)
    }
}

impl Serialize for AttachedTo {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        self.get().serialize(serializer)
    }
}

impl<'de> Deserialize<'de> for AttachedTo {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        Entity::deserialize(deserializer).map(Self::link)
    }
}

/// An [`Aabb`] as written: its two corners.
#[derive(Serialize, Deserialize)]
pub(crate) struct AabbData {
    min: Vec3,
    max: Vec3,
}

impl From<Aabb> for AabbData {
    fn from(b: Aabb) -> Self {
        Self {
            min: b.min(),
            max: b.max(),
        }
    }
}

impl TryFrom<AabbData> for Aabb {
    type Error = crate::AabbError;

    fn try_from(d: AabbData) -> Result<Self, Self::Error> {
        Self::new(d.min, d.max)
    }
}

/// An [`AutoTrack`] as written.
#[derive(Serialize, Deserialize)]
pub(crate) struct AutoTrackData {
    target: Entity,
    local_direction: Vec3,
    offset: Vec3,
}

impl From<AutoTrack> for AutoTrackData {
    fn from(t: AutoTrack) -> Self {
        Self {
            target: t.target,
            local_direction: t.local_direction,
            offset: t.offset,
        }
    }
}

impl TryFrom<AutoTrackData> for AutoTrack {
    type Error = String;

    /// The checks of `set_auto_tracking` that need no world (a dead target
    /// or a node tracking itself switches tracking off in the next frame,
    /// as for any other).
    fn try_from(d: AutoTrackData) -> Result<Self, String> {
        let AutoTrackData {
            target,
            local_direction,
            offset,
        } = d;
        crate::track::vectors(target, local_direction, offset).map_err(|(argument, zero)| {
            let value = if argument == "offset" {
                offset
            } else {
                local_direction
            };
            let problem = if zero { "is zero" } else { "is not finite" };
            format!("auto-tracking of {target:?}: {argument} {value} {problem}")
        })
    }
}
