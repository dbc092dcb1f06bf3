# Furnace test: a closed 2 x 2 x 2 box, every wall diffuse with albedo rho = 0.5, lit by a
# point light at its centre. Used by energy tests, which know the answer:
#   emitted power       Phi = 4 pi I                     = 12 pi  (I = 3)
#   absorbed power      = Phi (nothing escapes a closed box)
#   mean irradiance     E = Phi / ((1 - rho) A)          = 12 pi / (0.5 * 24) = pi
#   mean wall radiance  L = rho E / pi = 4 rho I / ((1 - rho) A) = 0.5
# (A = 24 is the total wall area; the series 1 + rho + rho^2 + ... sums the bounces).
# The camera is inside too, but no particular view matters.

image: {width: 64, height: 64}

camera: {position: [0, 1, 0.9], look_at: [0, 1, -1], up: [0, 1, 0], fov: 90}

materials:
  grey: {type: diffuse, albedo: 0.5}

shapes:
  # Six walls, each facing into the box: cross(edge1, edge2) points inwards.
  - {name: floor, type: quad, corner: [-1, 0, -1], edge1: [0, 0, 2], edge2: [2, 0, 0], material: grey}
  - {name: ceiling, type: quad, corner: [-1, 2, -1], edge1: [2, 0, 0], edge2: [0, 0, 2], material: grey}
  - {name: back wall, type: quad, corner: [-1, 0, -1], edge1: [2, 0, 0], edge2: [0, 2, 0], material: grey}
  - {name: front wall, type: quad, corner: [-1, 0, 1], edge1: [0, 2, 0], edge2: [2, 0, 0], material: grey}
  - {name: left wall, type: quad, corner: [-1, 0, -1], edge1: [0, 2, 0], edge2: [0, 0, 2], material: grey}
  - {name: right wall, type: quad, corner: [1, 0, -1], edge1: [0, 0, 2], edge2: [0, 2, 0], material: grey}

lights:
  - {type: point, position: [0, 1, 0], intensity: 3}

# No specular surfaces, so no caustic photons. 0.5^16 ~ 1.5e-5 of the energy is lost to
# the bounce cap.
photons: {caustic: 0, global: 100000, k: 100, max_radius: 0.2, max_bounces: 16}
sampling: {light_samples: 1, aa: 1}
