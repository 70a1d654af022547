use crate::clip::Clip;
use slotmap::SlotMap;

slotmap::new_key_type! {
    /// A stable handle to a clip in a [`ClipLibrary`]. A removed clip's id
    /// never names another clip.
    ///
    /// # Examples
    ///
    /// ```
    /// use hecs_scene_animation::{Clip, ClipLibrary};
    ///
    /// let mut library = ClipLibrary::new();
    /// let idle = library.add(Clip::builder("idle", 1.0).build()?);
    /// library.remove(idle);
    /// let run = library.add(Clip::builder("run", 1.0).build()?);
    /// assert_ne!(idle, run); // a removed clip's id names no other clip
    /// assert!(library.get(idle).is_none());
    /// # Ok::<(), hecs_scene_animation::ClipError>(())
    /// ```
    pub struct ClipId;
}

/// The arena of clips shared by every player: a clip played by 4,000 rigs
/// is stored once.
///
/// Removing a clip is allowed at any time: players that still play it stop
/// playing that state and [`sample_animations`](crate::sample_animations)
/// reports [`SampleEvent::ClipRemoved`](crate::SampleEvent::ClipRemoved);
/// nothing reads a removed clip.
///
/// # Examples
///
/// ```
/// use hecs_scene_animation::{Clip, ClipLibrary};
///
/// let mut library = ClipLibrary::new();
/// let walk = library.add(Clip::builder("walk", 2.0).build()?);
/// assert_eq!(library.get(walk).map(Clip::name), Some("walk"));
/// assert_eq!(library.find("walk"), Some(walk));
/// # Ok::<(), hecs_scene_animation::ClipError>(())
/// ```
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(transparent))]
#[derive(Debug, Default)]
pub struct ClipLibrary {
    clips: SlotMap<ClipId, Clip>,
}

impl ClipLibrary {
    /// An empty library.
    ///
    /// # Examples
    ///
    /// ```
    /// use hecs_scene_animation::ClipLibrary;
    ///
    /// let library = ClipLibrary::new();
    /// assert!(library.is_empty());
    /// ```
    #[must_use]
    pub fn new() -> Self {
        Self::default()
    }

    /// Stores a clip and returns its id.
    ///
    /// # Examples
    ///
    /// ```
    /// use hecs_scene_animation::{Clip, ClipLibrary};
    ///
    /// let mut library = ClipLibrary::new();
    /// let walk = library.add(Clip::builder("walk", 2.0).build()?);
    /// let run = library.add(Clip::builder("run", 1.0).build()?);
    /// assert_ne!(walk, run);
    /// assert_eq!(library.len(), 2);
    /// # Ok::<(), hecs_scene_animation::ClipError>(())
    /// ```
    pub fn add(&mut self, clip: Clip) -> ClipId {
        self.clips.insert(clip)
    }

    /// The clip with this id.
    ///
    /// # Examples
    ///
    /// ```
    /// use hecs_scene_animation::{Clip, ClipLibrary};
    ///
    /// let mut library = ClipLibrary::new();
    /// let walk = library.add(Clip::builder("walk", 2.0).build()?);
    /// assert_eq!(library.get(walk).map(Clip::length), Some(2.0));
    /// # Ok::<(), hecs_scene_animation::ClipError>(())
    /// ```
    #[must_use]
    pub fn get(&self, id: ClipId) -> Option<&Clip> {
        self.clips.get(id)
    }

    /// Removes a clip, returning it.
    ///
    /// # Examples
    ///
    /// ```
    /// use hecs_scene_animation::{Clip, ClipLibrary};
    ///
    /// let mut library = ClipLibrary::new();
    /// let walk = library.add(Clip::builder("walk", 2.0).build()?);
    /// assert_eq!(library.remove(walk).map(|c| c.name().to_owned()), Some("walk".to_owned()));
    /// assert!(library.remove(walk).is_none());
    /// assert!(library.is_empty());
    /// # Ok::<(), hecs_scene_animation::ClipError>(())
    /// ```
    pub fn remove(&mut self, id: ClipId) -> Option<Clip> {
        self.clips.remove(id)
    }

    /// The id of the first clip with this name.
    ///
    /// # Examples
    ///
    /// ```
    /// use hecs_scene_animation::{Clip, ClipLibrary};
    ///
    /// let mut library = ClipLibrary::new();
    /// let walk = library.add(Clip::builder("walk", 2.0).build()?);
    /// assert_eq!(library.find("walk"), Some(walk));
    /// assert_eq!(library.find("swim"), None);
    /// # Ok::<(), hecs_scene_animation::ClipError>(())
    /// ```
    #[must_use]
    pub fn find(&self, name: &str) -> Option<ClipId> {
        self.clips
            .iter()
            .find(|(_, c)| c.name() == name)
            .map(|(id, _)| id)
    }

    /// Every clip with its id.
    ///
    /// # Examples
    ///
    /// ```
    /// use hecs_scene_animation::{Clip, ClipLibrary};
    ///
    /// let mut library = ClipLibrary::new();
    /// let walk = library.add(Clip::builder("walk", 2.0).build()?);
    /// library.add(Clip::builder("run", 1.0).build()?);
    /// let mut names: Vec<_> = library.iter().map(|(_, c)| c.name()).collect();
    /// names.sort();
    /// assert_eq!(names, ["run", "walk"]);
    /// assert!(library.iter().any(|(id, c)| id == walk && c.name() == "walk"));
    /// # Ok::<(), hecs_scene_animation::ClipError>(())
    /// ```
    pub fn iter(&self) -> impl Iterator<Item = (ClipId, &Clip)> {
        self.clips.iter()
    }

    /// Number of clips.
    ///
    /// # Examples
    ///
    /// ```
    /// use hecs_scene_animation::{Clip, ClipLibrary};
    ///
    /// let mut library = ClipLibrary::new();
    /// let walk = library.add(Clip::builder("walk", 2.0).build()?);
    /// assert_eq!(library.len(), 1);
    /// library.remove(walk);
    /// assert_eq!(library.len(), 0);
    /// # Ok::<(), hecs_scene_animation::ClipError>(())
    /// ```
    #[must_use]
    pub fn len(&self) -> usize {
        self.clips.len()
    }

    /// Whether the library is empty.
    ///
    /// # Examples
    ///
    /// ```
    /// use hecs_scene_animation::{Clip, ClipLibrary};
    ///
    /// let mut library = ClipLibrary::new();
    /// assert!(library.is_empty());
    /// library.add(Clip::builder("walk", 2.0).build()?);
    /// assert!(!library.is_empty());
    /// # Ok::<(), hecs_scene_animation::ClipError>(())
    /// ```
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.clips.is_empty()
    }
}
