# Triangle meshes: an icosahedron read from an OBJ file (path relative to this file),
# scaled and moved to rest on a floor under an area light.
# meshes/icosahedron.obj is inscribed in the unit sphere, lowest vertices at
# y = -0.850651; with scale 0.6 they sit at -0.5104, hence translate y = 0.5104.

image: {width: 160, height: 120}

camera: {position: [0, 1.5, 3.5], look_at: [0, 0.5, 0], up: [0, 1, 0], fov: 40}

materials:
  floor: {type: diffuse, albedo: 0.7}
  clay: {type: diffuse, albedo: [0.7, 0.5, 0.35]}

shapes:
  - {name: floor, type: quad, corner: [-3, 0, -3], edge1: [0, 0, 6], edge2: [6, 0, 0], material: floor}
  - {name: icosahedron, type: mesh, file: meshes/icosahedron.obj, translate: [0, 0.5104, 0], scale: 0.6, material: clay}

lights:
  # Floor radiance under it: 0.7 * 10 * 1 / 2.5^2 / pi ~ 0.36.
  - {type: area, center: [0.5, 2.5, 0.5], edge1: [1, 0, 0], edge2: [0, 0, 1], radiance: 10}

photons: {caustic: 0, global: 20000, k: 50, max_radius: 0.1}
sampling: {light_samples: 16, aa: 2}
