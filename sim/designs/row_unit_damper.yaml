# Design variant (thesis §5.4, first recommendation): "including spring/damper elements in the
# design to improve attenuation of inputs from the terrain and absorb the kinetic energy of the
# row unit to reduce vibration amplitude".  A hydraulic damper parallel to each row-unit cylinder.
name: row_unit_damper
description: viscous damper across each row-unit cylinder
base: ../plotdrill.yaml
effects:
  - name: "drillrig.studies.designs:RowUnitDamper"
    params:
      damping_ns_per_m: 4000.0
approximation: |
  The kernel has a viscous term on the row-unit cylinder's rate of extension (coefficient
  cylinder_viscous_ns_per_m, neutral in the base set) but no parameter-set key for it, so the
  design sets it with the RowUnitDamper effect (plug-in interface, module:Class name).  The
  value is an estimate: see the design study's notes for its effect on the 4 Hz bounce.
  Neglected: damper compliance and its force-velocity non-linearity (blow-off valves).
