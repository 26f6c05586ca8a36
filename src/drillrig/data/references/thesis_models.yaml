# The models `drillrig compare --reference thesis` judges side by side: the gain from each step.
# Written by analysis/thesis_calibration.py.
schema: drillrig.reference_models
version: 1
reference: thesis
models:
- label: baseline
  parameter_set: ../sim/plotdrill.yaml
  note: the packaged parameter set
- label: calibrated
  parameter_set: ../sim/plotdrill_thesis_calibrated.yaml
  note: fitted to the calibration statements (Fig. 4.5 variance changes, Fig. 4.9
    force changes)
- label: calibrated + loose_soil_depth + velocity_dependent_sinkage
  parameter_set: ../sim/plotdrill_thesis_calibrated.yaml
  overrides:
    masses.row_unit_kg: 54.2025
    tires.packer.stiffness_n_per_m: 118700.0
    tires.packer.damping_ns_per_m: 1184.16
    soil.tilled.n: 0.496802
    soil.tilled.kphi: 3903940.0
    terrain.feedback_fraction: 0.75
    row_unit.link_viscous_nms_per_rad: 75.7952
  effects:
  - name: loose_soil_depth
    params:
      softening_exponent: 1.50965
  - name: velocity_dependent_sinkage
    params:
      sinkage_rate_exponent: 0.450965
  note: significant in the diagnosis (references/thesis_diagnosis.json); baseline
    refitted with it
