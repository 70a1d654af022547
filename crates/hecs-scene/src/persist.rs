//! Saving and restoring a world's hecs-scene components with hecs's own
//! serializers (the `serde` feature; docs/GUIDE.md, "Saving a world with
//! serde").
//!
//! Every public component of the graph and the animation crates is
//! `Serialize` / `Deserialize`, entities by their bits as hecs writes them.
//! This module names them ([`SceneComponent`]) and gives the per-entity
//! and per-archetype steps hecs's contexts are made of, so that a game's
//! own context adds its components beside ours in a few lines; for a world
//! that holds only ours, [`SceneContext`] is the whole context.
//!
//! The clip library is not in the world: save [`Scene::clips`] (a
//! `ClipLibrary` is `Serialize`) beside it. The caches of a `Scene` are
//! not saved: a fresh `Scene` rebuilds them in its first update, and the
//! restored world transforms are the same bits (derived by the same pass
//! from the same local transforms).
//!
//! [`Scene::clips`]: crate::Scene::clips
//!
//! # Examples
//!
//! ```
//! use hecs_scene::persist::SceneContext;
//! use hecs_scene::prelude::*;
//!
//! let mut world = hecs::World::new();
//! let root = world.spawn_node(LocalTransform::from_translation(glam::Vec3::X));
//! let child = world.spawn_child(root, LocalTransform::from_translation(glam::Vec3::Y))?;
//! let mut scene = Scene::new();
//! scene.update(&mut world, 0.0);
//!
//! let mut json = Vec::new();
//! let mut out = serde_json::Serializer::new(&mut json);
//! hecs::serialize::row::serialize(&world, &mut SceneContext::default(), &mut out)?;
//! let mut input = serde_json::Deserializer::from_slice(&json);
//! let mut restored = hecs::serialize::row::deserialize(&mut SceneContext::default(), &mut input)?;
//!
//! Scene::new().update(&mut restored, 0.0);
//! assert_eq!(
//!     restored.get::<&WorldTransform>(child)?.translation,
//!     world.get::<&WorldTransform>(child)?.translation,
//! );
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use hecs::serialize::{column, row};
use hecs::{Archetype, ColumnBatchBuilder, ColumnBatchType, EntityBuilder, EntityRef};
use serde::de::{MapAccess, SeqAccess};
use serde::ser::{SerializeMap, SerializeTuple};
use serde::{Deserialize, Serialize};
use std::any::TypeId;

/// Calls `$m!` with every saved component: its id and its type.
macro_rules! scene_components {
    ($m:ident) => {
        $m! {
            LocalTransform: hecs_scene_graph::LocalTransform,
            WorldTransform: hecs_scene_graph::WorldTransform,
            Inherit: hecs_scene_graph::Inherit,
            InitialTransform: hecs_scene_graph::InitialTransform,
            FixedYawAxis: hecs_scene_graph::FixedYawAxis,
            Parent: hecs_scene_graph::Parent,
            Children: hecs_scene_graph::Children,
            ChildOf: hecs_scene_graph::ChildOf,
            Name: hecs_scene_graph::Name,
            AttachedTo: hecs_scene_graph::AttachedTo,
            Objects: hecs_scene_graph::Objects,
            Visible: hecs_scene_graph::Visible,
            QueryMask: hecs_scene_graph::QueryMask,
            LocalBounds: hecs_scene_graph::LocalBounds,
            AutoTrack: hecs_scene_graph::AutoTrack,
            AnimationPlayer: hecs_scene_animation::AnimationPlayer,
            AnimatedBy: hecs_scene_animation::AnimatedBy,
        }
    };
}

macro_rules! define {
    ($($id:ident: $ty:ty,)*) => {
        /// The id under which each hecs-scene component is written: its
        /// type's name.
        ///
        /// # Examples
        ///
        /// ```
        /// use hecs_scene::persist::SceneComponent;
        ///
        /// let id = serde_json::to_string(&SceneComponent::LocalTransform)?;
        /// assert_eq!(id, "\"LocalTransform\"");
        /// assert_eq!(serde_json::from_str::<SceneComponent>(&id)?, SceneComponent::LocalTransform);
        /// # Ok::<(), Box<dyn std::error::Error>>(())
        /// ```
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
        pub enum SceneComponent {
            $(
                #[doc = concat!("The `", stringify!($id), "` component.")]
                $id,
            )*
        }

        /// Row step: writes every hecs-scene component of `entity` into
        /// `map` (call it from your `row::SerializeContext`, then add your
        /// own components and end the map).
        ///
        /// # Errors
        ///
        /// The serializer's.
        ///
        /// # Examples
        ///
        /// ```
        /// use hecs::serialize::row::{self, SerializeContext};
        /// use hecs_scene::prelude::*;
        /// use serde::ser::SerializeMap;
        ///
        /// struct Game;
        /// impl SerializeContext for Game {
        ///     fn serialize_entity<S: SerializeMap>(&mut self, e: hecs::EntityRef<'_>, mut map: S) -> Result<S::Ok, S::Error> {
        ///         hecs_scene::persist::serialize_row(&e, &mut map)?; // ours; then the game's own
        ///         map.end()
        ///     }
        /// }
        /// let mut world = hecs::World::new();
        /// world.spawn_node(LocalTransform::IDENTITY);
        /// let mut json = Vec::new();
        /// row::serialize(&world, &mut Game, &mut serde_json::Serializer::new(&mut json))?;
        /// assert!(String::from_utf8(json)?.contains("\"LocalTransform\""));
        /// # Ok::<(), Box<dyn std::error::Error>>(())
        /// ```
        pub fn serialize_row<S: SerializeMap>(entity: &EntityRef<'_>, map: &mut S) -> Result<(), S::Error> {
            $(row::try_serialize::<$ty, _, _>(entity, &SceneComponent::$id, map)?;)*
            Ok(())
        }

        /// Row step: reads the value of component `id` from `map` into
        /// `entity`.
        ///
        /// # Errors
        ///
        /// The deserializer's, or a value its component refuses (a box
        /// with `min > max`, an invalid clip state …), naming it.
        ///
        /// # Examples
        ///
        /// ```
        /// use hecs::serialize::row::{self, DeserializeContext};
        /// use hecs_scene::persist::{SceneContext, deserialize_row_value};
        /// use hecs_scene::prelude::*;
        /// use serde::de::MapAccess;
        ///
        /// struct Game;
        /// impl DeserializeContext for Game {
        ///     fn deserialize_entity<'de, M: MapAccess<'de>>(&mut self, mut map: M, e: &mut hecs::EntityBuilder) -> Result<(), M::Error> {
        ///         while let Some(id) = map.next_key()? {
        ///             deserialize_row_value(id, &mut map, e)?;
        ///         }
        ///         Ok(())
        ///     }
        /// }
        /// let mut world = hecs::World::new();
        /// let node = world.spawn_node(LocalTransform::from_translation(glam::Vec3::X));
        /// let mut json = Vec::new();
        /// row::serialize(&world, &mut SceneContext::default(), &mut serde_json::Serializer::new(&mut json))?;
        /// let restored = row::deserialize(&mut Game, &mut serde_json::Deserializer::from_slice(&json))?;
        /// assert_eq!(restored.get::<&LocalTransform>(node)?.translation, glam::Vec3::X);
        /// # Ok::<(), Box<dyn std::error::Error>>(())
        /// ```
        pub fn deserialize_row_value<'de, M: MapAccess<'de>>(
            id: SceneComponent,
            map: &mut M,
            entity: &mut EntityBuilder,
        ) -> Result<(), M::Error> {
            match id {
                $(SceneComponent::$id => {
                    entity.add::<$ty>(map.next_value()?);
                })*
            }
            Ok(())
        }

        /// Column step: how many hecs-scene components `archetype` has.
        ///
        /// # Examples
        ///
        /// ```
        /// use hecs_scene::persist::component_count;
        /// use hecs_scene::prelude::*;
        ///
        /// struct Health(u32); // a game's own component: not counted
        /// let mut world = hecs::World::new();
        /// let node = world.spawn_node(LocalTransform::IDENTITY);
        /// world.insert_one(node, Health(3))?;
        /// let counts: Vec<usize> = world.archetypes().filter(|a| !a.is_empty()).map(component_count).collect();
        /// // A node: LocalTransform, WorldTransform, Inherit, InitialTransform,
        /// // Children, Objects.
        /// assert_eq!(counts, [6]);
        /// # Ok::<(), Box<dyn std::error::Error>>(())
        /// ```
        #[must_use]
        pub fn component_count(archetype: &Archetype) -> usize {
            let ours = [$(TypeId::of::<$ty>(),)*];
            archetype.component_types().filter(|t| ours.contains(t)).count()
        }

        /// Column step: writes the ids of `archetype`'s hecs-scene
        /// components.
        ///
        /// # Errors
        ///
        /// The serializer's.
        ///
        /// # Examples
        ///
        /// ```
        /// use hecs_scene::persist::{SceneContext, serialize_component_ids};
        /// use hecs_scene::prelude::*;
        ///
        /// // `SceneContext` writes each archetype's ids with this step.
        /// let mut world = hecs::World::new();
        /// world.spawn_node(LocalTransform::IDENTITY);
        /// let mut json = Vec::new();
        /// hecs::serialize::column::serialize(&world, &mut SceneContext::default(), &mut serde_json::Serializer::new(&mut json))?;
        /// let text = String::from_utf8(json)?;
        /// assert!(text.contains("[\"LocalTransform\",\"WorldTransform\",\"Inherit\""), "{text}");
        /// # Ok::<(), Box<dyn std::error::Error>>(())
        /// ```
        pub fn serialize_component_ids<S: SerializeTuple>(archetype: &Archetype, out: &mut S) -> Result<(), S::Error> {
            $(column::try_serialize_id::<$ty, _, _>(archetype, &SceneComponent::$id, out)?;)*
            Ok(())
        }

        /// Column step: writes `archetype`'s hecs-scene columns, in the
        /// order of [`serialize_component_ids`].
        ///
        /// # Errors
        ///
        /// The serializer's.
        ///
        /// # Examples
        ///
        /// ```
        /// use hecs::serialize::column::{self, SerializeContext};
        /// use hecs_scene::persist;
        /// use hecs_scene::prelude::*;
        /// use serde::ser::SerializeTuple;
        ///
        /// struct Game;
        /// impl SerializeContext for Game {
        ///     fn component_count(&self, a: &hecs::Archetype) -> usize {
        ///         persist::component_count(a)
        ///     }
        ///     fn serialize_component_ids<S: SerializeTuple>(&mut self, a: &hecs::Archetype, mut out: S) -> Result<S::Ok, S::Error> {
        ///         persist::serialize_component_ids(a, &mut out)?;
        ///         out.end()
        ///     }
        ///     fn serialize_components<S: SerializeTuple>(&mut self, a: &hecs::Archetype, mut out: S) -> Result<S::Ok, S::Error> {
        ///         persist::serialize_components(a, &mut out)?;
        ///         out.end()
        ///     }
        /// }
        /// let mut world = hecs::World::new();
        /// world.spawn_node(LocalTransform::from_translation(glam::Vec3::new(0.0, 7.0, 0.0)));
        /// let mut json = Vec::new();
        /// column::serialize(&world, &mut Game, &mut serde_json::Serializer::new(&mut json))?;
        /// assert!(String::from_utf8(json)?.contains("7.0"));
        /// # Ok::<(), Box<dyn std::error::Error>>(())
        /// ```
        pub fn serialize_components<S: SerializeTuple>(archetype: &Archetype, out: &mut S) -> Result<(), S::Error> {
            $(column::try_serialize::<$ty, _>(archetype, out)?;)*
            Ok(())
        }

        /// Column step: adds component `id` to the archetype being read.
        ///
        /// # Examples
        ///
        /// ```
        /// use hecs_scene::persist::{SceneComponent, add_to_batch};
        /// use hecs_scene::prelude::*;
        ///
        /// let mut batch = hecs::ColumnBatchType::new();
        /// add_to_batch(SceneComponent::LocalTransform, &mut batch);
        /// add_to_batch(SceneComponent::WorldTransform, &mut batch);
        /// let mut builder = batch.into_batch(1);
        /// builder.writer::<LocalTransform>().expect("added").push(LocalTransform::IDENTITY).ok();
        /// builder.writer::<WorldTransform>().expect("added").push(WorldTransform::IDENTITY).ok();
        /// let mut world = hecs::World::new();
        /// world.spawn_column_batch(builder.build().expect("every column filled"));
        /// assert_eq!(world.query::<&LocalTransform>().iter().count(), 1);
        /// ```
        pub fn add_to_batch(id: SceneComponent, batch: &mut ColumnBatchType) {
            match id {
                $(SceneComponent::$id => {
                    batch.add::<$ty>();
                })*
            }
        }

        /// Column step: reads the column of component `id`.
        ///
        /// # Errors
        ///
        /// The deserializer's, or a value its component refuses.
        ///
        /// # Examples
        ///
        /// ```
        /// use hecs_scene::persist::SceneContext;
        /// use hecs_scene::prelude::*;
        ///
        /// // `SceneContext` reads each archetype's columns with this step.
        /// let mut world = hecs::World::new();
        /// let node = world.spawn_node(LocalTransform::from_translation(glam::Vec3::Z));
        /// let mut json = Vec::new();
        /// hecs::serialize::column::serialize(&world, &mut SceneContext::default(), &mut serde_json::Serializer::new(&mut json))?;
        /// let restored = hecs::serialize::column::deserialize(&mut SceneContext::default(), &mut serde_json::Deserializer::from_slice(&json))?;
        /// assert_eq!(restored.get::<&LocalTransform>(node)?.translation, glam::Vec3::Z);
        /// # Ok::<(), Box<dyn std::error::Error>>(())
        /// ```
        pub fn deserialize_column<'de, A: SeqAccess<'de>>(
            id: SceneComponent,
            entity_count: u32,
            seq: &mut A,
            batch: &mut ColumnBatchBuilder,
        ) -> Result<(), A::Error> {
            match id {
                $(SceneComponent::$id => column::deserialize_column::<$ty, _>(entity_count, seq, batch),)*
            }
        }
    };
}

scene_components!(define);

/// A complete context for hecs's `serialize::row` and `serialize::column`
/// over a world that holds only hecs-scene components (other components
/// are left out; the caches' own entities are written without
/// components, and restored as empty entities, which the caches ignore).
///
/// # Examples
///
/// ```
/// use hecs_scene::persist::SceneContext;
/// use hecs_scene::prelude::*;
///
/// let mut world = hecs::World::new();
/// let root = world.spawn_node(LocalTransform::IDENTITY);
/// let child = world.spawn_child(root, LocalTransform::IDENTITY)?;
/// let mut json = Vec::new();
/// hecs::serialize::row::serialize(&world, &mut SceneContext::default(), &mut serde_json::Serializer::new(&mut json))?;
/// let restored = hecs::serialize::row::deserialize(&mut SceneContext::default(), &mut serde_json::Deserializer::from_slice(&json))?;
/// assert_eq!(restored.get::<&Parent>(child)?.get(), root);
/// assert_eq!(restored.get::<&Children>(root)?.as_slice(), [child]);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug, Default)]
pub struct SceneContext {
    /// The component ids of the archetype being read (column format).
    components: Vec<SceneComponent>,
}

impl row::SerializeContext for SceneContext {
    fn serialize_entity<S: SerializeMap>(
        &mut self,
        entity: EntityRef<'_>,
        mut map: S,
    ) -> Result<S::Ok, S::Error> {
        serialize_row(&entity, &mut map)?;
        map.end()
    }
}

impl row::DeserializeContext for SceneContext {
    fn deserialize_entity<'de, M: MapAccess<'de>>(
        &mut self,
        mut map: M,
        entity: &mut EntityBuilder,
    ) -> Result<(), M::Error> {
        while let Some(id) = map.next_key()? {
            deserialize_row_value(id, &mut map, entity)?;
        }
        Ok(())
    }
}

impl column::SerializeContext for SceneContext {
    fn component_count(&self, archetype: &Archetype) -> usize {
        component_count(archetype)
    }

    fn serialize_component_ids<S: SerializeTuple>(
        &mut self,
        archetype: &Archetype,
        mut out: S,
    ) -> Result<S::Ok, S::Error> {
        serialize_component_ids(archetype, &mut out)?;
        out.end()
    }

    fn serialize_components<S: SerializeTuple>(
        &mut self,
        archetype: &Archetype,
        mut out: S,
    ) -> Result<S::Ok, S::Error> {
        serialize_components(archetype, &mut out)?;
        out.end()
    }
}

impl column::DeserializeContext for SceneContext {
    fn deserialize_component_ids<'de, A: SeqAccess<'de>>(
        &mut self,
        mut seq: A,
    ) -> Result<ColumnBatchType, A::Error> {
        self.components.clear();
        let mut batch = ColumnBatchType::new();
        while let Some(id) = seq.next_element()? {
            add_to_batch(id, &mut batch);
            self.components.push(id);
        }
        Ok(batch)
    }

    fn deserialize_components<'de, A: SeqAccess<'de>>(
        &mut self,
        entity_count: u32,
        mut seq: A,
        batch: &mut ColumnBatchBuilder,
    ) -> Result<(), A::Error> {
        for &id in &self.components {
            deserialize_column(id, entity_count, &mut seq, batch)?;
        }
        Ok(())
    }
}
