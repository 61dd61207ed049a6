# terra sweep examples/sweep.yaml -o sweep.parquet: 2 tires × 8 soils × 5 pressures ×
# 2 loads × 5 slips = 800 cases, the first axis slowest (docs/sweep.md).
axes:
  tire: [14.00-24-10PR-FG, 23.5-25-12PR-Y103]
  soil: all
  inflation_pressure: 0.8:2.4:0.4 kgf/cm**2
  load: [1000 kgf, 2000 kgf]
  slip: 0:1:0.25
fixed:
  law: 1-x^k
