//! An OGRE tutorial scene (the basic tutorials' node, camera and animation
//! steps) written line by line in hecs-scene, each OGRE 1.12 call in a
//! comment above its counterpart. docs/GUIDE.md has the table
//! "OGRE → hecs-scene".
//!
//! `cargo run -p hecs-scene --example ogre_port -- --frames 120`
//! (`--frames`: frames of 1/60 s, 120 by default).

use glam::{Quat, Vec3};
use hecs::World;
use hecs_scene::TransformSpace::{Local, Parent as InParent, World as InWorld};
use hecs_scene::prelude::*;

mod common;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let frames = common::frames_from_args(120)?;
    // Ogre::SceneManager* scnMgr = root->createSceneManager();
    let mut world = World::new();
    let mut scene = Scene::new();

    // SceneNode* root = scnMgr->getRootSceneNode();
    let root = world.spawn_node(LocalTransform::IDENTITY);

    // SceneNode* ogreNode = root->createChildSceneNode(Vector3(0, 48, 0));
    let ogre_node = world.spawn_child(
        root,
        LocalTransform::from_translation(Vec3::new(0.0, 48.0, 0.0)),
    )?;
    // ogreNode->attachObject(scnMgr->createEntity("ogrehead.mesh"));
    let head = world.spawn((
        Name::from("ogrehead"),
        LocalBounds(Aabb::from_center(Vec3::ZERO, Vec3::splat(20.0))?),
    ));
    world.attach_object(ogre_node, head)?;

    // SceneNode* ogreNode2 = root->createChildSceneNode(Vector3(84, 48, 0));
    // ogreNode2->setScale(2, 1.2, 1);
    let ogre_node2 = world.spawn_child(
        root,
        LocalTransform::new(
            Vec3::new(84.0, 48.0, 0.0),
            Quat::IDENTITY,
            Vec3::new(2.0, 1.2, 1.0),
        ),
    )?;

    // SceneNode* ogreNode3 = ogreNode2->createChildSceneNode();
    // ogreNode3->setPosition(0, 104, 0);
    // ogreNode3->roll(Degree(-90));
    let ogre_node3 = world.spawn_child(ogre_node2, LocalTransform::IDENTITY)?;
    world
        .node_mut(ogre_node3)?
        .set_position(Vec3::new(0.0, 104.0, 0.0))?;
    world
        .node_mut(ogre_node3)?
        .roll((-90f32).to_radians(), Local)?;

    // ogreNode->translate(Vector3(0, 0, 10), Node::TS_WORLD);
    world
        .node_mut(ogre_node)?
        .translate(Vec3::new(0.0, 0.0, 10.0), InWorld)?;

    // SceneNode* camNode = root->createChildSceneNode(Vector3(0, 47, 222));
    // camNode->setFixedYawAxis(true);   // the default axis, +Y
    // camNode->lookAt(Vector3(0, 0, 0), Node::TS_PARENT);
    let cam_node = world.spawn_child(
        root,
        LocalTransform::from_translation(Vec3::new(0.0, 47.0, 222.0)),
    )?;
    world
        .node_mut(cam_node)?
        .set_fixed_yaw_axis(Some(Vec3::Y))?;
    world.node_mut(cam_node)?.look_at(Vec3::ZERO, InParent)?;

    // camNode->yaw(Degree(10)); camNode->pitch(Degree(-5));
    world.node_mut(cam_node)?.yaw(10f32.to_radians(), Local)?;
    world
        .node_mut(cam_node)?
        .pitch((-5f32).to_radians(), Local)?;

    // SceneNode* lightNode = root->createChildSceneNode(Vector3(20, 80, 50));
    // lightNode->setAutoTracking(true, ogreNode2);  // faces -Z at it
    let light_node = world.spawn_child(
        root,
        LocalTransform::from_translation(Vec3::new(20.0, 80.0, 50.0)),
    )?;
    world
        .node_mut(light_node)?
        .set_auto_tracking(Some(ogre_node2), Vec3::NEG_Z, Vec3::ZERO)?;

    // Animation* anim = scnMgr->createAnimation("walk", 4);
    // NodeAnimationTrack* track = anim->createNodeTrack(0, ogreNode);
    // track->createNodeKeyFrame(0)->setTranslate(Vector3(0, 48, 10)); ...
    // AnimationState* walk = scnMgr->createAnimationState("walk");
    // walk->setEnabled(true); walk->setLoop(true);
    world.insert_one(ogre_node, Name::from("ogre"))?;
    let walk = Clip::builder("walk", 4.0)
        .translation(
            "ogre",
            Interpolation::Linear,
            [
                (0.0, Vec3::new(0.0, 48.0, 10.0)),
                (2.0, Vec3::new(100.0, 48.0, 10.0)),
                (4.0, Vec3::new(0.0, 48.0, 10.0)),
            ],
        )
        .build()?;
    let walk = scene.clips.add(walk);
    let player = world.spawn(());
    let walk_state = bind_clip(
        &mut world,
        player,
        &scene.clips,
        walk,
        &Binding::Names { root },
        ApplyMode::Absolute,
    )?;

    // bool frameRenderingQueued(const FrameEvent& evt) {
    //     walk->addTime(evt.timeSinceLastFrame);
    //     ... // SceneManager::_updateSceneGraph, then _updateBounds
    // }
    for frame in 0..frames {
        scene.update(&mut world, 1.0 / 60.0);
        if frame % 30 == 29 {
            // ogreNode->_getDerivedPosition();
            let ogre = world.node(ogre_node)?.world_position();
            let time = world
                .get::<&AnimationPlayer>(player)?
                .state(walk_state)
                .map_or(0.0, |s| s.playback.time());
            println!("t = {time:.2} s: ogre node at {ogre:.2}");
        }
    }
    // ogreNode3->_getDerivedPosition(); _getDerivedOrientation();
    let third = world.node(ogre_node3)?;
    println!(
        "ogreNode3 derived: position {:.2}, orientation {:.3}",
        third.world_position(),
        third.world_rotation()
    );
    // camNode->getOrientation() * Vector3::NEGATIVE_UNIT_Z
    let cam_dir = world.node(cam_node)?.world_rotation() * Vec3::NEG_Z;
    println!("camera looks along {cam_dir:.3}");
    // lightNode->getOrientation() * Vector3::NEGATIVE_UNIT_Z
    let light_dir = world.node(light_node)?.world_rotation() * Vec3::NEG_Z;
    let to_target = (world.node(ogre_node2)?.world_position()
        - world.node(light_node)?.world_position())
    .normalize();
    println!("light looks along {light_dir:.3}, its target lies along {to_target:.3}");
    // ogreNode->_getWorldAABB();
    if let Some(b) = scene.bounds().node_bounds(ogre_node) {
        println!("ogre node's world box: {b}");
    }
    Ok(())
}
