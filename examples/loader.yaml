# An all-wheel-drive wheel loader pushing into a pile: both axles driven, 10.4 t on four
# 17.5-25 12PR tires (Table 1: 2600 kgf at 1.1 kgf/cm²), the loaded bucket on the front axle.
name: Wheel loader, all-wheel drive
tire: 17.5-25-12PR-Y67A
inflation_pressure: 1.1 kgf/cm**2
required_pull: 1500 kgf        # the push into the pile
axles:
  - wheels: 2
    load: 3000 kgf             # per wheel
    driven: true
  - wheels: 2
    load: 2200 kgf
    driven: true
