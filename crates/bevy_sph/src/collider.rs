//! Colliders: [`SphCollider`] on an entity turns its shape (or its mesh) into boundary
//! particles or an analytic collider; [`SphColliderHierarchy`] on a glTF scene root does that
//! for the meshes the scene spawns.

use crate::clock::Sph;
use crate::fluid::FluidParticles;
use bevy::gltf::GltfMeshName;
use bevy::mesh::{Indices, PrimitiveTopology, VertexAttributeValues};
use bevy::prelude::*;
use bevy::world_serialization::{WorldAssetRoot, WorldInstanceReady};
use sph::boundary::{BoundaryId, BoundaryMotion, BoundarySet, Pose};
use sph::collider::Collider;
use sph::error::ValidationError;
use sph::sampling;
use sph::shape::Shape;

/// How the collider acts on the fluid.
#[derive(Reflect, Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ColliderRepresentation {
    /// Akinci 2012 boundary particles: they take part in the SPH sums (accurate, holds water).
    #[default]
    BoundaryParticles,
    /// An analytic shape: particles that enter it are pushed out (cheap; the report's way).
    Analytic,
}

/// A collider for the fluid: a core [`Shape`] in the entity's local frame (metres, half
/// extents; scaled by the transform), placed by its transform. With
/// [`BoundaryMotion::Kinematic`] its boundary particles follow the transform every fixed step
/// and carry its velocity. A [`Shape::Mesh`] with no vertices ([`SphCollider::from_mesh`])
/// takes the triangles of the entity's own [`Mesh3d`].
#[derive(Component, Reflect, Debug, Clone, PartialEq)]
#[reflect(Component)]
#[require(Transform)]
pub struct SphCollider {
    /// Geometry, in the entity's local frame.
    pub shape: Shape,
    /// Boundary particles or analytic.
    pub representation: ColliderRepresentation,
    /// Static or kinematic.
    pub motion: BoundaryMotion,
}

impl SphCollider {
    /// A static collider of boundary particles with this shape.
    pub fn new(shape: Shape) -> Self {
        Self {
            shape,
            representation: ColliderRepresentation::BoundaryParticles,
            motion: BoundaryMotion::Static,
        }
    }

    /// A solid box.
    pub fn cuboid(half_extents: Vec3) -> Self {
        Self::new(Shape::Cuboid { half_extents })
    }

    /// A closed tank with inner walls at ±`half_extents`.
    pub fn tank(half_extents: Vec3, thickness: f32) -> Self {
        Self::new(Shape::Tank {
            half_extents,
            thickness,
        })
    }

    /// A sphere.
    pub fn sphere(radius: f32) -> Self {
        Self::new(Shape::Sphere { radius })
    }

    /// A capped cylinder along local y.
    pub fn cylinder(radius: f32, half_height: f32) -> Self {
        Self::new(Shape::Cylinder {
            radius,
            half_height,
        })
    }

    /// An open cup along local y (origin at the inner floor's centre).
    pub fn cup(inner_radius: f32, inner_height: f32, wall_thickness: f32) -> Self {
        Self::new(Shape::Cup {
            inner_radius,
            inner_height,
            wall_thickness,
        })
    }

    /// A ground plane (analytic).
    pub fn plane(normal: Vec3) -> Self {
        Self::new(Shape::Plane { normal }).analytic()
    }

    /// The entity's own mesh.
    pub fn from_mesh() -> Self {
        Self::new(Shape::Mesh {
            vertices: Vec::new(),
            triangles: Vec::new(),
        })
    }

    /// Make it follow its transform.
    pub fn kinematic(mut self) -> Self {
        self.motion = BoundaryMotion::Kinematic;
        self
    }

    /// Use the analytic representation.
    pub fn analytic(mut self) -> Self {
        self.representation = ColliderRepresentation::Analytic;
        self
    }
}

/// What the sync system knows of a collider (added by the plugin).
#[derive(Component, Debug, Clone)]
pub struct SphColliderBody {
    /// The boundary set, for the particle representation.
    pub boundary: Option<BoundaryId>,
    /// Boundary particles in the set.
    pub particles: usize,
    built: Option<(SphCollider, Vec3, f32)>,
    last_pose: Option<(Vec3, Quat)>,
}

impl SphColliderBody {
    /// Forgets the boundary set (the world was replaced): the next fixed step samples the
    /// collider into the new world.
    pub(crate) fn rebuild(&mut self) {
        self.boundary = None;
        self.particles = 0;
        self.built = None;
    }
}

/// Builds colliders for the meshes of a glTF scene once it has spawned.
///
/// Put it on the entity that holds the scene's [`WorldAssetRoot`]. When the scene instance is
/// ready, every descendant with a [`Mesh3d`] whose node or mesh name is in `names` (all meshes
/// if `names` is empty) gets an [`SphCollider::from_mesh`] with this representation and
/// motion; then this component removes itself and an [`SphCollidersReady`] message is sent. If
/// the glTF fails to load, an error is logged, [`SphColliderHierarchyFailed`] is sent, and the
/// app goes on.
#[derive(Component, Reflect, Debug, Clone, Default, PartialEq)]
#[reflect(Component)]
pub struct SphColliderHierarchy {
    /// Node or mesh names to build colliders for; empty means every mesh.
    pub names: Vec<String>,
    /// Representation of the built colliders.
    pub representation: ColliderRepresentation,
    /// Motion of the built colliders.
    pub motion: BoundaryMotion,
}

impl SphColliderHierarchy {
    /// Colliders for the meshes with these node or mesh names.
    pub fn named(names: impl IntoIterator<Item = impl Into<String>>) -> Self {
        Self {
            names: names.into_iter().map(Into::into).collect(),
            ..Default::default()
        }
    }
}

/// Sent when an [`SphColliderHierarchy`] has built its colliders.
#[derive(Message, Debug, Clone, PartialEq, Eq)]
pub struct SphCollidersReady {
    /// The scene root.
    pub root: Entity,
    /// How many colliders were built.
    pub colliders: usize,
}

/// Sent when the scene of an [`SphColliderHierarchy`] failed to load.
#[derive(Message, Debug, Clone, PartialEq, Eq)]
pub struct SphColliderHierarchyFailed {
    /// The scene root.
    pub root: Entity,
    /// What went wrong.
    pub error: String,
}

/// The names a mesh entity of a glTF scene can be matched by.
type MeshNames = (
    Option<&'static Name>,
    Option<&'static GltfMeshName>,
    Option<&'static ChildOf>,
);

/// The collider entities the sync system reads.
type ColliderItem = (
    Entity,
    &'static SphCollider,
    Option<&'static Name>,
    Option<&'static Mesh3d>,
    Option<&'static mut SphColliderBody>,
);

/// What [`current_global_transform`] reads of an entity and its ancestors.
pub(crate) type HierarchyItem = (
    Option<&'static Transform>,
    Option<&'static GlobalTransform>,
    Option<&'static ChildOf>,
);

/// The entity's global transform as its `Transform` and its ancestors' make it now: the
/// local transforms composed up the hierarchy, so that a move made in this schedule, before
/// Bevy's transform propagation (in `PostUpdate`), counts in this step. An ancestor without a
/// `Transform` contributes its `GlobalTransform` (or nothing) and ends the walk.
pub(crate) fn current_global_transform(
    entity: Entity,
    hierarchy: &Query<HierarchyItem>,
) -> GlobalTransform {
    let mut global = GlobalTransform::IDENTITY;
    let mut at = Some(entity);
    // a hierarchy deeper than this is a cycle or a mistake; what was composed so far stands
    for _ in 0..256 {
        let Some(e) = at else {
            break;
        };
        let Ok((local, propagated, parent)) = hierarchy.get(e) else {
            break;
        };
        match local {
            Some(t) => global = GlobalTransform::from(*t) * global,
            None => {
                if let Some(g) = propagated {
                    global = *g * global;
                }
                break;
            }
        }
        at = parent.map(ChildOf::parent);
    }
    global
}

/// Observer: a scene instance is ready; build colliders for its meshes.
pub(crate) fn build_hierarchy_colliders(
    ready: On<WorldInstanceReady>,
    roots: Query<&SphColliderHierarchy>,
    children: Query<&Children>,
    meshes: Query<MeshNames, With<Mesh3d>>,
    names: Query<&Name>,
    mut commands: Commands,
    mut done: MessageWriter<SphCollidersReady>,
) {
    let root = ready.entity;
    let Ok(spec) = roots.get(root) else {
        return;
    };
    let mut built = 0;
    for entity in children.iter_descendants(root) {
        let Ok((name, mesh_name, parent)) = meshes.get(entity) else {
            continue;
        };
        let node_name = parent.and_then(|p| names.get(p.parent()).ok());
        let matches = spec.names.is_empty()
            || spec.names.iter().any(|n| {
                name.is_some_and(|x| x.as_str() == n)
                    || mesh_name.is_some_and(|x| &x.0 == n)
                    || node_name.is_some_and(|x| x.as_str() == n)
            });
        if matches {
            let mut collider = SphCollider::from_mesh();
            collider.representation = spec.representation;
            collider.motion = spec.motion;
            commands.entity(entity).insert(collider);
            built += 1;
        }
    }
    if built == 0 {
        warn!(
            "bevy_sph: SphColliderHierarchy on {root}: no mesh matched {:?}",
            spec.names
        );
    }
    commands.entity(root).remove::<SphColliderHierarchy>();
    done.write(SphCollidersReady {
        root,
        colliders: built,
    });
}

/// Reports scenes of collider hierarchies that failed to load, and stops waiting for them.
pub(crate) fn watch_hierarchy_loads(
    roots: Query<(Entity, &WorldAssetRoot), With<SphColliderHierarchy>>,
    server: Option<Res<AssetServer>>,
    mut commands: Commands,
    mut failed: MessageWriter<SphColliderHierarchyFailed>,
) {
    let Some(server) = server else {
        return;
    };
    for (entity, root) in &roots {
        if let bevy::asset::LoadState::Failed(err) = server.load_state(&root.0) {
            let error = format!("{err}");
            error!("bevy_sph: the scene of collider hierarchy {entity} failed to load: {error}");
            commands.entity(entity).remove::<SphColliderHierarchy>();
            failed.write(SphColliderHierarchyFailed {
                root: entity,
                error,
            });
        }
    }
}

/// Triangles of a triangle-list mesh with `scale` applied (local frame); the error names the
/// mesh attribute at fault (`primitive_topology`, `positions`, `indices`).
pub fn mesh_triangles(mesh: &Mesh, scale: Vec3) -> Result<Vec<[Vec3; 3]>, ValidationError> {
    if mesh.primitive_topology() != PrimitiveTopology::TriangleList {
        return Err(ValidationError::new(
            "primitive_topology",
            format!("{:?} is not a triangle list", mesh.primitive_topology()),
        ));
    }
    let positions = match mesh.try_attribute_option(Mesh::ATTRIBUTE_POSITION) {
        Ok(Some(VertexAttributeValues::Float32x3(p))) => p,
        Ok(_) => {
            return Err(ValidationError::new(
                "positions",
                "the mesh has no Float32x3 positions",
            ));
        }
        Err(e) => {
            return Err(ValidationError::new(
                "positions",
                format!("mesh data not available: {e}"),
            ));
        }
    };
    let vertex = |i: usize| -> Result<Vec3, ValidationError> {
        positions
            .get(i)
            .map(|p| Vec3::from(*p) * scale)
            .ok_or_else(|| {
                ValidationError::new(
                    "indices",
                    format!("index {i} beyond the {} vertices", positions.len()),
                )
            })
    };
    let mut out = Vec::new();
    match mesh.try_indices_option() {
        Ok(Some(indices)) => {
            let idx: Vec<usize> = match indices {
                Indices::U16(v) => v.iter().map(|&i| i as usize).collect(),
                Indices::U32(v) => v.iter().map(|&i| i as usize).collect(),
            };
            for t in idx.chunks_exact(3) {
                out.push([vertex(t[0])?, vertex(t[1])?, vertex(t[2])?]);
            }
        }
        Ok(None) => {
            for t in 0..positions.len() / 3 {
                out.push([vertex(3 * t)?, vertex(3 * t + 1)?, vertex(3 * t + 2)?]);
            }
        }
        Err(e) => {
            return Err(ValidationError::new(
                "indices",
                format!("mesh indices not available: {e}"),
            ));
        }
    }
    Ok(out)
}

/// Whether the shape stands for the entity's own mesh.
fn is_entity_mesh(shape: &Shape) -> bool {
    matches!(shape, Shape::Mesh { vertices, .. } if vertices.is_empty())
}

/// Boundary particles of a shape in its local frame, scaled (the entity's own mesh for an
/// empty [`Shape::Mesh`]).
fn sample_shape(
    shape: &Shape,
    scale: Vec3,
    spacing: f32,
    mesh: Option<&Mesh>,
) -> Result<Vec<Vec3>, ValidationError> {
    if is_entity_mesh(shape) {
        let mesh = mesh.ok_or_else(|| ValidationError::whole("the entity has no loaded Mesh3d"))?;
        let tris = mesh_triangles(mesh, scale)?;
        return sampling::triangle_mesh(&tris, spacing).map_err(ValidationError::from);
    }
    shape.scaled(scale).sample(spacing)
}

/// The analytic collider for a shape at a pose (`None` for a mesh).
fn analytic(shape: &Shape, scale: Vec3, translation: Vec3, rotation: Quat) -> Option<Collider> {
    let (shape, mode) = shape.scaled(scale).analytic()?;
    let mut c = Collider::new(shape, translation).with_rotation(rotation);
    c.mode = mode;
    Some(c)
}

/// Angular velocity that turns `from` into `to` in `dt`.
fn angular_velocity(from: Quat, to: Quat, dt: f32) -> Vec3 {
    let mut delta = to * from.inverse();
    if delta.w < 0.0 {
        delta = -delta;
    }
    delta.to_scaled_axis() / dt
}

/// Keeps the core's boundary sets and analytic colliders in step with the [`SphCollider`]
/// entities.
#[allow(clippy::too_many_arguments)]
pub(crate) fn sync_colliders(
    mut commands: Commands,
    mut fluid: ResMut<FluidParticles>,
    meshes: Option<Res<Assets<Mesh>>>,
    clock: Res<Time<Sph>>,
    mut colliders: Query<ColliderItem>,
    hierarchy: Query<HierarchyItem>,
    mut removed: RemovedComponents<SphCollider>,
    orphans: Query<(), (With<SphColliderBody>, Without<SphCollider>)>,
) {
    let dt = clock.delta_secs();
    let spacing = fluid.world().settings().spacing();
    // colliders removed from their entity, or despawned with it
    for entity in removed.read() {
        if let Some(id) = fluid.collider_sets.remove(&entity) {
            fluid.world_mut().boundaries.remove(id);
        }
        if orphans.contains(entity) {
            commands.entity(entity).remove::<SphColliderBody>();
        }
    }
    let mut new_sets = Vec::new();
    let (world, scene_colliders, _) = fluid.world_and_scene();
    // the scene file's analytic colliders, then the entities'
    world.colliders.clear();
    world.colliders.extend_from_slice(scene_colliders);
    for (entity, collider, name, mesh3d, body) in &mut colliders {
        let transform = current_global_transform(entity, &hierarchy);
        let (scale, rotation, translation) = transform.to_scale_rotation_translation();
        let mut body = match body {
            Some(b) => b,
            None => {
                commands.entity(entity).insert(SphColliderBody {
                    boundary: None,
                    particles: 0,
                    built: None,
                    last_pose: None,
                });
                continue;
            }
        };
        let (last_t, last_r) = body.last_pose.unwrap_or((translation, rotation));
        let (lin, ang) = if collider.motion == BoundaryMotion::Kinematic && dt > 0.0 {
            (
                (translation - last_t) / dt,
                angular_velocity(last_r, rotation, dt),
            )
        } else {
            (Vec3::ZERO, Vec3::ZERO)
        };
        body.last_pose = Some((translation, rotation));
        // a handle into another world (the fluid resource was replaced) or to a removed set:
        // sample the collider into this world
        if body
            .boundary
            .is_some_and(|id| !world.boundaries.contains(id))
        {
            body.rebuild();
        }
        match collider.representation {
            ColliderRepresentation::Analytic => {
                if let Some(mut c) = analytic(&collider.shape, scale, translation, rotation) {
                    c.linear_velocity = lin;
                    c.angular_velocity = ang;
                    world.colliders.push(c);
                } else {
                    warn_once!("bevy_sph: {entity}: a mesh collider needs boundary particles");
                }
            }
            ColliderRepresentation::BoundaryParticles => {
                let key = (collider.clone(), scale, spacing);
                if body.built.as_ref() != Some(&key) {
                    let mesh = mesh3d.and_then(|m| meshes.as_ref()?.get(&m.0));
                    if is_entity_mesh(&collider.shape) && mesh.is_none() {
                        continue; // wait for the mesh to load
                    }
                    match sample_shape(&collider.shape, scale, spacing, mesh) {
                        Ok(points) => {
                            if let Some(id) = body.boundary.take() {
                                world.boundaries.remove(id);
                            }
                            let motion = collider.motion;
                            let label = name.map_or_else(|| format!("{entity}"), |n| n.to_string());
                            body.particles = points.len();
                            let pose = Pose {
                                translation,
                                rotation,
                            };
                            let id =
                                world.add_boundary(BoundarySet::new(label, motion, points, pose));
                            body.boundary = Some(id);
                            new_sets.push((entity, id));
                        }
                        Err(e) => {
                            error!("bevy_sph: collider {entity} cannot be built: {e}");
                        }
                    }
                    body.built = Some(key);
                }
                if collider.motion == BoundaryMotion::Kinematic
                    && let Some(set) = body.boundary.and_then(|id| world.boundaries.get_mut(id))
                {
                    // start the fixed step at the last pose; the substeps carry the set to the
                    // current one with this velocity
                    set.pose = Pose {
                        translation: last_t,
                        rotation: last_r,
                    };
                    set.linear_velocity = lin;
                    set.angular_velocity = ang;
                }
            }
        }
    }
    fluid.collider_sets.extend(new_sets);
}
