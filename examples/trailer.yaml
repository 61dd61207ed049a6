# A towed two-axle trailer: no driven axle, so it needs a tractor. Its rolling resistance
# (and, on a grade, its weight's share of the slope) is what the tractor must pull.
# 10.4 t on four 13.5-20 10PR tires at their Table 1 load and pressure (2600 kgf, 2.4 kgf/cm²).
name: Two-axle trailer
tire: 13.5-20-10PR-FG
inflation_pressure: 2.4 kgf/cm**2
axles:
  - wheels: 2
    axle_load: 5200 kgf
    driven: false
  - wheels: 2
    axle_load: 5200 kgf
    driven: false
