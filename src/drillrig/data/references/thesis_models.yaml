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
- label: calibrated + loose_soil_depth + coulomb_friction
  parameter_set: ../sim/plotdrill_thesis_calibrated.yaml
  overrides:
    masses.row_unit_kg: 53.5726
    tires.packer.stiffness_n_per_m: 118700.0
    tires.packer.damping_ns_per_m: 800.0
    soil.tilled.n: 0.466233
    soil.tilled.kphi: 4160000.0
    terrain.feedback_fraction: 0.528034
    row_unit.link_viscous_nms_per_rad: 76.9676
  effects:
  - name: loose_soil_depth
    params:
      softening_exponent: 1.50965
  - name: coulomb_friction
    params:
      link_coulomb_nm: 300.0
  note: significant and confirmed by simulation in the diagnosis (references/thesis_diagnosis.json);
    baseline refitted with it
