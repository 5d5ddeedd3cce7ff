"""`Scene.from_trimesh`: trimesh's meshes and scenes as halfway scenes.

trimesh is optional: this module imports it when it is called, never when halfway is imported.
Materials go through the conversion halfway's glTF importer applies, and UVs are flipped to
glTF's origin, so a trimesh object renders as trimesh's own glTF export of it loads.
"""

import math

import numpy as np

from . import Camera, Material, Scene


def from_trimesh(obj, smooth=True):
    import trimesh

    scene = Scene()
    if isinstance(obj, trimesh.Trimesh):
        scene.add_instance(_add_mesh(scene, obj, smooth))
        return scene
    if not isinstance(obj, trimesh.Scene):
        raise ValueError(f"mesh_or_scene must be a trimesh.Trimesh or trimesh.Scene, not {type(obj).__name__}")
    meshes = {}
    for node in obj.graph.nodes_geometry:
        world_from_model, name = obj.graph[node]
        geometry = obj.geometry[name]
        if not isinstance(geometry, trimesh.Trimesh):
            continue  # points and paths are no triangles
        if name not in meshes:
            meshes[name] = _add_mesh(scene, geometry, smooth)
        scene.add_instance(meshes[name], np.asarray(world_from_model, dtype=np.float64))
    if obj.has_camera:
        camera = obj.camera
        scene.add_camera(
            Camera.from_matrix(
                obj.camera_transform, yfov=math.radians(float(camera.fov[1])), znear=float(camera.z_near), zfar=camera.z_far
            )
        )
    return scene


def _add_mesh(scene, mesh, smooth):
    visual = mesh.visual
    colors = uvs = None
    material = None
    if visual.kind == "vertex":
        colors = np.asarray(visual.vertex_colors)
    elif visual.kind == "texture":
        if visual.uv is not None and len(visual.uv) == len(mesh.vertices):
            uv = np.asarray(visual.uv, dtype=np.float64)
            uvs = np.column_stack([uv[:, 0], 1.0 - uv[:, 1]])  # trimesh's v runs up, glTF's down
        material = _material(visual.material)
    elif visual.kind == "face":
        # One color per face: each face its own three vertices.
        faces = np.asarray(mesh.faces)
        positions = np.asarray(mesh.vertices)[faces].reshape(-1, 3)
        normals = np.asarray(mesh.vertex_normals)[faces].reshape(-1, 3) if smooth else None
        colors = np.repeat(np.asarray(visual.face_colors), 3, axis=0)
        m = scene.add_material(Material.metallic_roughness())
        return scene.add_mesh(positions, np.arange(len(positions)).reshape(-1, 3), m, normals=normals, colors=colors)
    m = scene.add_material(material or Material.metallic_roughness())
    normals = np.asarray(mesh.vertex_normals) if smooth else None
    return scene.add_mesh(np.asarray(mesh.vertices), np.asarray(mesh.faces), m, normals=normals, colors=colors, uvs=uvs)


def _material(material):
    """A trimesh material as halfway's: PBR as glTF states it (trimesh's SimpleMaterial through
    its own to_pbr, as its glTF export does)."""
    if material is None:
        return None
    if not hasattr(material, "baseColorFactor") and hasattr(material, "to_pbr"):
        material = material.to_pbr()
    base = material.baseColorFactor
    base = (1.0, 1.0, 1.0, 1.0) if base is None else _unit(base)
    metallic = 1.0 if material.metallicFactor is None else float(material.metallicFactor)
    roughness = 1.0 if material.roughnessFactor is None else float(material.roughnessFactor)
    emissive = (0.0, 0.0, 0.0) if material.emissiveFactor is None else tuple(float(v) for v in material.emissiveFactor[:3])
    texture = None
    if material.baseColorTexture is not None:
        image = material.baseColorTexture
        texture = np.asarray(image.convert("RGBA") if image.mode not in ("RGB", "RGBA") else image)
    return Material.metallic_roughness(
        base_color=base,
        metallic=metallic,
        roughness=roughness,
        emissive=emissive,
        texture=texture,
        double_sided=bool(material.doubleSided),
    )


def _unit(color):
    """A color of 3 or 4 channels, uint8 or floats, as 4 floats in [0, 1]."""
    c = np.asarray(color)
    c = c / 255.0 if c.dtype.kind in "ui" else c.astype(np.float64)
    return tuple(float(v) for v in c[:4]) + ((1.0,) if len(c) == 3 else ())
