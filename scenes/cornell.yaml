# The paper's scene (its Table 1; docs/METHOD.md §5-6): a closed Cornell-style room with
# three spheres on the floor - diffuse, mirror and glass - lit by one rectangular area
# light under the ceiling, rendered at 300 x 450.
#
# Units: metres, right-handed, y up. The room spans x in [-1, 1] (2 wide), y in [0, 3]
# (3 high) and z in [-1.5, 1.5] (3 deep): taller than wide, like the portrait image.
# The camera stands inside, just in front of the front wall, looking at the back wall.
# Every wall is a quad whose normal cross(edge1, edge2) points into the room.
#
# Light level: under the light, E ~ L A / d^2 = 40 * 0.36 / 3^2 = 1.6, so the white floor's
# direct radiance is 0.75 * 1.6 / pi ~ 0.38; interreflection in the closed room adds to it.

image: {width: 300, height: 450}

camera:
  position: [0, 1.5, 1.45]
  look_at: [0, 1.2, -1.5]
  up: [0, 1, 0]
  fov: 70

materials:
  white: {type: diffuse, albedo: 0.75}
  red: {type: diffuse, albedo: [0.75, 0.15, 0.15]}
  green: {type: diffuse, albedo: [0.15, 0.75, 0.15]}
  mirror: {type: mirror, reflectance: 0.95}
  glass: {type: dielectric, ior: 1.5, tint: 1}

shapes:
  # The room: six inward-facing walls.
  - {name: floor, type: quad, corner: [-1, 0, -1.5], edge1: [0, 0, 3], edge2: [2, 0, 0], material: white}
  - {name: ceiling, type: quad, corner: [-1, 3, -1.5], edge1: [2, 0, 0], edge2: [0, 0, 3], material: white}
  - {name: back wall, type: quad, corner: [-1, 0, -1.5], edge1: [2, 0, 0], edge2: [0, 3, 0], material: white}
  - {name: front wall, type: quad, corner: [-1, 0, 1.5], edge1: [0, 3, 0], edge2: [2, 0, 0], material: white}
  - {name: left wall, type: quad, corner: [-1, 0, -1.5], edge1: [0, 3, 0], edge2: [0, 0, 3], material: red}
  - {name: right wall, type: quad, corner: [1, 0, -1.5], edge1: [0, 0, 3], edge2: [0, 3, 0], material: green}
  # The three spheres, resting on the floor (center.y = radius).
  - {name: diffuse sphere, type: sphere, center: [-0.5, 0.38, -0.95], radius: 0.38, material: white}
  - {name: mirror sphere, type: sphere, center: [0.45, 0.38, -1.0], radius: 0.38, material: mirror}
  - {name: glass sphere, type: sphere, center: [0.2, 0.38, -0.45], radius: 0.38, material: glass}

lights:
  # 0.6 x 0.6 (30 % of the room's width), 1e-3 under the ceiling, emitting downwards:
  # cross(edge1, edge2) = cross(+x, +z) = -y. Power = pi * A * L = pi * 0.36 * 40 ~ 45 W.
  - {type: area, center: [0, 2.999, -0.5], edge1: [0.6, 0, 0], edge2: [0, 0, 0.6], radiance: 40}

# Photon budgets of the paper's Table 1 (its conventional column). max_radius = 3 % of the room's width: about the radius that holds
# k = 100 of ~700k stored global photons on the room's 42 m^2 of walls.
photons: {caustic: 25000, global: 500000, k: 100, max_radius: 0.06, filter: cone, cone_k: 1.1, max_bounces: 16}

# m = 8 x 8 stratified light samples, n x n = 4 x 4 anti-aliasing sub-samples, both modes.
sampling: {light_samples: 64, aa: 4, max_specular_depth: 32, min_throughput: 0.01}

output: {exposure: 0}

# The adaptive method: the paper's coarse budgets (its adaptive column); m and n as above.
adaptive: {photons: true, light: true, aa: true, order: 1, caustic: 5000, global: 100000}

mode: adaptive   # the CLI's --mode overrides it
seed: 1
