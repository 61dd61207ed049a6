# A two-axle site dumper with rear drive and central tire inflation, on Table 1 tires.
# Loaded: 16 t on four 23.5-25 12PR tires (Table 1 gives 5000 kgf at 1.5 kgf/cm² for them),
# climbing a 5 % haul-road grade. The operator may set any pressure from 0.8 to 2.5 kgf/cm².
name: Site dumper, rear drive
tire: 23.5-25-12PR-Y103
pressure_range: [0.8 kgf/cm**2, 2.5 kgf/cm**2]
grade: 5 %
axles:
  - wheels: 2              # front: steered, not driven
    axle_load: 7000 kgf
    driven: false
  - wheels: 2              # rear: driven, under the body
    axle_load: 9000 kgf
    driven: true
