"""Build the static world of a scenario: floor, lights, the part (real holes), obstacles, tags."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import sapien

from components.scenario import Obstacle, Part, Tag
from components.scenario.objects import TaggedLink
from sim import groups
from sim.errors import SimError
from sim.meshes import prism
from sim.plate import decompose_plate
from sim.poses import to_sapien
from sim.tags import write_tag_mesh


def create_scene(physics_dt_s: float) -> sapien.Scene:
    """A scene with CPU PhysX, the floor and lights.

    Args:
        physics_dt_s: Physics step, in seconds.
    """
    scene = sapien.Scene()
    scene.set_timestep(physics_dt_s)
    scene.set_ambient_light([0.45, 0.45, 0.45])
    scene.add_directional_light([0.3, 0.6, -1.0], [0.8, 0.8, 0.8])
    scene.add_point_light([1.0, -1.5, 2.5], [3.0, 3.0, 3.0])
    floor = sapien.render.RenderMaterial(base_color=[0.55, 0.55, 0.5, 1.0])
    ground = scene.add_ground(0.0, render_material=floor)
    for component in ground.components:
        if isinstance(component, sapien.physx.PhysxRigidStaticComponent):
            for shape in component.collision_shapes:
                shape.set_collision_groups(list(groups.FLOOR_GROUPS))
    return scene


def _material(rgb: tuple[float, float, float]) -> sapien.render.RenderMaterial:
    return sapien.render.RenderMaterial(base_color=[*rgb, 1.0], roughness=0.8)


def _static(builder: sapien.ActorBuilder, name: str, pose: sapien.Pose) -> sapien.Entity:
    builder.collision_groups = list(groups.WORLD_GROUPS)
    builder.set_initial_pose(pose)
    return builder.build_static(name=name)


def build_part(scene: sapien.Scene, part: Part, assets: Path) -> sapien.Entity:
    """The plate as a static body of convex pieces, with its through-holes and tags.

    Args:
        scene: The scene.
        part: The part (its frame is the entity's frame).
        assets: Folder for generated tag meshes.

    Returns:
        The part's entity.
    """
    pieces = decompose_plate(
        part.width_m, part.height_m, [(h.position_m, h.diameter_m) for h in part.holes]
    )
    t = part.thickness_m
    meshes = [prism(polygon, -t, 0.0) for polygon in pieces.prisms]
    for (cx, cy), (hx, hy) in pieces.boxes:
        corners = [(cx - hx, cy - hy), (cx + hx, cy - hy), (cx + hx, cy + hy), (cx - hx, cy + hy)]
        meshes.append(prism(corners, -t, 0.0))
    # Shapes cannot be attached to a body already in an entity: build the entity by hand.
    body = sapien.physx.PhysxRigidStaticComponent()
    render = sapien.render.RenderBodyComponent()
    material = _material(part.color_rgb)
    physx_material = sapien.physx.get_default_material()
    for mesh in meshes:
        shape = sapien.physx.PhysxCollisionShapeConvexMesh(
            mesh.vertices, [1.0, 1.0, 1.0], physx_material
        )
        shape.set_collision_groups(list(groups.WORLD_GROUPS))
        body.attach(shape)
        render.attach(sapien.render.RenderShapeTriangleMesh(*mesh, material))
    entity = sapien.Entity()
    entity.name = part.name
    entity.add_component(body)
    entity.add_component(render)
    entity.set_pose(to_sapien(part.pose.matrix()))
    scene.add_entity(entity)
    _add_tags(scene, part, entity, assets)
    return entity


def add_tag_visuals(builder: sapien.ActorBuilder, tags: Sequence[Tag], assets: Path) -> None:
    """Add each tag as a textured quad visual at its pose in the builder's body frame.

    Args:
        builder: The actor builder of the body carrying the tags (static or dynamic: the tags
            move with it).
        tags: The tags, poses in the body's frame.
        assets: Folder for generated tag meshes.
    """
    for tag in tags:
        obj = write_tag_mesh(tag.id, tag.size_m, assets)
        builder.add_visual_from_file(str(obj), to_sapien(tag.pose.matrix()))


def add_link_tags(
    builder: sapien.ArticulationBuilder, tagged_links: Sequence[TaggedLink], assets: Path
) -> None:
    """Add the tags of the robot's tagged links to their link builders (they move with them).

    Raises:
        SimError: If a tagged link is not a link of the articulation.
    """
    links = {lb.name: lb for lb in builder.link_builders}
    for tagged in tagged_links:
        if tagged.link not in links:
            raise SimError(f"tagged link {tagged.link!r} is not a link of the robot")
        add_tag_visuals(links[tagged.link], tagged.tags, assets)


def _add_tags(scene: sapien.Scene, part: Part, entity: sapien.Entity, assets: Path) -> None:
    if not part.tags:
        return
    builder = scene.create_actor_builder()
    add_tag_visuals(builder, part.tags, assets)
    builder.set_initial_pose(entity.pose)
    builder.build_static(name=f"{part.name}_tags")


def build_obstacles(scene: sapien.Scene, obstacles: tuple[Obstacle, ...]) -> list[sapien.Entity]:
    """Static boxes (the stand, ...)."""
    entities = []
    for obstacle in obstacles:
        builder = scene.create_actor_builder()
        half = tuple(s / 2 for s in obstacle.size_m)
        builder.add_box_collision(sapien.Pose(), half)
        builder.add_box_visual(sapien.Pose(), half, material=_material(obstacle.color_rgb))
        entities.append(_static(builder, obstacle.name, to_sapien(obstacle.pose.matrix())))
    return entities
