# The verification registry: each entry is a run a user can type (a scene and its --sets) and
# the figures read from its summary.json; each figure has a reference and a target chosen from
# the physics and the method's order, written by hand. No command writes this file: the figures
# measured are a record apart (docs/verification.json, written by `sandbox verify --write`).
#
# A target is one of: {below: X} (the figure under X), {within: X} (|figure - reference| <= X),
# {above: X} (the figure over X). A figure with no reference has `record: lower | higher | any`
# instead: which way is better, or `any` where a change either way is a finding.
# `metrics:` gives each metric's reference, source and target; a check in an entry may override
# them (`{metric: NAME, target: ..., basis: ...}`).

metrics:
  velocity_error:
    reference: 0
    source: g t, the mean velocity of a falling block (relative error)
    target: {below: 1.0e-12}
    basis: a uniform body falls exactly under the update; what is left is f64 round-off
  momentum_drift:
    reference: 0
    source: the initial total momentum (relative drift)
    target: {below: 1.0e-12}
    basis: the transfers conserve momentum exactly; what is left is f64 round-off
  pressure_error:
    reference: 0
    source: rho g depth (RMS of the row-averaged error over rho g H)
    target: {below: 0.01}
    basis: a column at rest carries its weight; its row means to 1% of rho g H
  pressure_noise:
    reference: 0
    source: rho g depth, particle by particle (RMS about the hydrostatic field over rho g H)
    target: {below: 0.1}
    basis: every pressure field to a tenth of rho g H
  frequency_error:
    reference: 0
    source: "the first axial mode of a bar fixed at one end, omega = (pi / 2L) sqrt(E' / rho)"
  front_error:
    reference: 0
    source: Martin and Moyce (1952), the surge front's x / a against t sqrt(2 g / a), at the frozen gate lag 0.232
    target: {below: 0.05}
    basis: the front within 5% of the experiment, with one gate lag for every run and grid
  front_error_raw:
    source: Martin and Moyce (1952), the front with no gate lag
    record: lower
    basis: the experiment's gate lifts in finite time, which an instant release does not model; a diagnostic
  pressure_scatter.water:
    reference: 0
    source: the water's particle pressures about the plane of their 2 x 2-cell block, RMS over rho g H
    target: {below: 0.1}
    basis: every pressure field to a tenth of rho g H
  E2_rel.alpha:
    reference: 0
    source: "the rigid-body solution of the drag strip (E2_rel: alpha's mean square velocity error over |w0|^2)"
  terminal_velocity_error:
    reference: 0
    source: the terminal velocity m g / (mu V) of a disk in a fixed stone
    target: {below: 0.01}
    basis: svf_node's drag reaches the terminal velocity within 1%
  pore_pressure_error:
    reference: 0
    source: the static pore pressure rho_w g depth (RMS over rho_w g h0)
    target: {below: 0.1}
    basis: every pressure field to a tenth of rho g H
  max_saturation:
    reference: 1
    source: full pores (the largest nodal saturation)
    target: {within: 0.05}
    basis: pores hold no more water than they have room for, to 5%
  darcy_ratio:
    reference: 1
    source: Darcy's rate k (h + L) / L
    target: {within: 0.05}
    basis: Darcy's law within 5%
  drainage_rate/darcy_rate:
    reference: 1
    source: Darcy's rate through the stone (drainage_rate over darcy_rate)
    target: {within: 0.05}
    basis: Darcy's law within 5%
  darcy_flux_ratio:
    reference: 1
    source: Darcy's flux k (h + L) / L through the stone
    target: {within: 0.05}
    basis: Darcy's law within 5%, at any stiffness of the drag
  pressure_field_error:
    reference: 0
    source: the water's pressure against the 1-D seepage solution, RMS over rho_w g h0
    target: {below: 0.1}
    basis: every pressure field to a tenth of rho g H
  pressure_field_error_rows:
    reference: 0
    source: "the water's pressure against the 1-D seepage solution, RMS over rho_w g h0: its row means"
    target: {below: 0.1}
    basis: every pressure field to a tenth of rho g H
  pressure_field_error_within:
    reference: 0
    source: "the water's pressure against the 1-D seepage solution, RMS over rho_w g h0: about its row's mean"
    target: {below: 0.1}
    basis: every pressure field to a tenth of rho g H
  pressure_field_error_stone:
    reference: 0
    source: "the water's pressure against the 1-D seepage solution, RMS over rho_w g h0: the stone's particles"
    target: {below: 0.1}
    basis: every pressure field to a tenth of rho g H
  stone_expansion:
    reference: 0
    source: full pores (the mean volumetric strain of the stone's water)
    target: {within: 1.0e-3}
    basis: no more than the water's own static compression, rho_w g h0 / K = 0.75 / 676 = 1.1e-3
  stone_fill:
    reference: 1
    source: "full pores: the stone's water mass over rho n V"
    target: {within: 0.05}
    basis: pores filled to 5%
  surface_flatness:
    reference: 0
    source: a flat surface above the stone (the top heights' standard deviation over the depth)
    target: {below: 0.03}
    basis: "flat to a particle spacing: (h / 2) over the depth, (1/64) / 0.5 = 0.031"
  penetration_spread:
    reference: 0
    source: an even front (its spread across the width over the stone's thickness)
    target: {below: 0.125}
    basis: "even to one cell: h over the stone's thickness, (1/32) / 0.25"
  consolidation_error.0.05:
    reference: 0
    source: Terzaghi's series at T_v = 0.05
    target: {below: 0.03}
    basis: Terzaghi within 3%
  consolidation_error.0.2:
    reference: 0
    source: Terzaghi's series at T_v = 0.2
    target: {below: 0.03}
    basis: Terzaghi within 3%
  consolidation_error.0.5:
    reference: 0
    source: Terzaghi's series at T_v = 0.5
    target: {below: 0.03}
    basis: Terzaghi within 3%
  settlement_error:
    reference: 0
    source: the settlement of Terzaghi's series
    target: {below: 0.03}
    basis: Terzaghi within 3%
  undrained_ratio:
    reference: 1
    source: Skempton's B p0, B = 0.984
    target: {within: 0.05}
    basis: the undrained load shared as Skempton's B says, within 5%
  tip_deflection_ratio:
    reference: 1
    source: Timoshenko's plane-strain tip deflection (shear correction 5/6)
    target: {within: 0.03}
    basis: a beam that bends, within 3% of Timoshenko
  tip_deflection_ratio_eb:
    reference: 1
    source: Euler-Bernoulli's tip deflection (bending alone)
    target: {within: 0.055}
    basis: "Timoshenko's 3%, plus the shear term Euler-Bernoulli leaves out (2.5% at L / t = 8)"
  surface_slope:
    reference: 0
    source: a level surface (the final slope over the initial one)
  residual_speed:
    reference: 0
    source: at rest (the largest particle speed at the end)
  toe_displacement:
    reference: 0
    source: a dry embankment stands (how far its toe moves)
    target: {below: 0.0042}
    basis: "it stands: less than a tenth of a cell (h = 3 / 72); its elastic settlement, rho g H^2 / 2M = 6.6e-4, is inside that"
  crest_settlement:
    reference: 0
    source: a dry embankment stands (how far its crest settles)
    target: {below: 0.0042}
    basis: "it stands: less than a tenth of a cell (h = 3 / 72); its elastic settlement, rho g H^2 / 2M = 6.6e-4, is inside that"
  slide_displacement:
    reference: 0
    source: a dry slope stands (how far its face slides)
    target: {below: 0.0042}
    basis: "it stands: less than a tenth of a cell (h = 3 / 72)"
  front_time.25:
    source: when the seepage front reaches 25% of the base
    record: any
    basis: no analytic reference for this embankment; a change either way is a finding
  front_time.50:
    source: when the seepage front reaches 50% of the base
    record: any
    basis: no analytic reference for this embankment; a change either way is a finding
  front_time.75:
    source: when the seepage front reaches 75% of the base
    record: any
    basis: no analytic reference for this embankment; a change either way is a finding
  breakthrough_time:
    source: when the seepage front reaches the downstream toe
    record: any
    basis: no analytic reference for this embankment; a change either way is a finding
  infiltration_time.50:
    source: when the rain has soaked half the plateau's depth
    record: any
    basis: no analytic reference for this slope; a change either way is a finding
  infiltration_time.90:
    source: when the rain has soaked 0.9 of the plateau's depth
    record: any
    basis: no analytic reference for this slope; a change either way is a finding

entries:
  - name: free_fall
    table: Measured results
    scene: free_fall
    test: "tests/scenes/test_scenes.py::test_free_fall_follows_g_t_and_keeps_its_mass"
    tier: fast
    quick: true
    note: "round-off"
    checks:
      - "velocity_error"
  - name: colliding_blocks
    table: Measured results
    scene: colliding_blocks
    test: "tests/scenes/test_scenes.py::test_colliding_blocks_conserve_momentum"
    tier: fast
    quick: true
    note: "round-off"
    checks:
      - "momentum_drift"
  - name: hydrostatic_column
    table: Measured results
    scene: hydrostatic_column
    test: "tests/scenes/test_scenes.py::test_hydrostatic_column_settles_to_rho_g_depth"
    tier: fast
    quick: true
    checks:
      - "pressure_error"
      - "pressure_noise"
  - name: vibrating_bar_h1
    table: Measured results
    scene: vibrating_bar
    sets:
      - "domain.cells=[26,1]"
    test: "tests/scenes/test_scenes.py::test_vibrating_bar_frequency_converges_under_refinement"
    tier: fast
    note: "h = 1"
    checks:
      - metric: "frequency_error"
        target: {below: 0.001}
        basis: "the first mode to 0.1% at 25 cells along the bar"
  - name: vibrating_bar
    table: Measured results
    scene: vibrating_bar
    test: "tests/scenes/test_scenes.py::test_vibrating_bar_frequency_converges_under_refinement"
    tier: fast
    quick: true
    note: "h = 0.5 (the shipped grid, 52 x 2); the test also asks it below h = 1's"
    checks:
      - metric: "frequency_error"
        target: {below: 0.00025}
        basis: "second order in h: a quarter of h = 1's 0.1% at h = 0.5"
  - name: vibrating_bar_h025
    table: Measured results
    scene: vibrating_bar
    sets:
      - "domain.cells=[104,4]"
    test: "tests/scenes/test_scenes.py::test_vibrating_bar_fine_grid_beats_default"
    tier: verification
    note: "h = 0.25; the test also asks it below h = 0.5's"
    checks:
      - metric: "frequency_error"
        target: {below: 6.25e-05}
        basis: "second order in h: a sixteenth of h = 1's 0.1% at h = 0.25"
  - name: vibrating_bar_nu03
    table: Measured results
    scene: vibrating_bar
    sets:
      - "phases.bar.material.bulk_modulus=83.33333333333333"
      - "phases.bar.material.shear_modulus=38.46153846153846"
      - "time.end=12"
    test: "tests/scenes/test_scenes.py::test_vibrating_bar_at_nu_03_follows_the_plane_strain_axial_modulus"
    tier: fast
    note: "against the old reference K + 4G/3 the test asks an error above 0.05"
    checks:
      - metric: "frequency_error"
        target: {below: 0.005}
        basis: "the plane-strain axial modulus E / (1 - nu^2) to 0.5% of the frequency (K + 4G/3 would be 11% off at nu = 0.3)"
  - name: dam_break
    table: Measured results
    scene: dam_break
    test: "tests/scenes/test_scenes.py::test_dam_break_front_against_martin_and_moyce"
    tier: fast
    note: "h = a/16; front_shift, the lag this run alone would fit, is a diagnostic"
    checks:
      - "front_error"
      - "front_error_raw"
      - "pressure_scatter.water"
  - name: dam_break_a32
    table: Measured results
    scene: dam_break
    sets:
      - "domain.cells=[128,80]"
    test: "tests/scenes/test_scenes.py::test_dam_break_finer_grid"
    tier: verification
    note: "h = a/32"
    checks:
      - "front_error"
      - "front_error_raw"
  - name: drag_relaxation_bangbang_node
    table: Drag between phases
    scene: drag_relaxation
    sets:
      - "domain.cells=[32,16]"
      - "interaction.scheme=bangbang_node"
    test: "tests/engine/interaction/test_interaction.py::test_drag_relaxation_against_the_rigid_body_solution[bangbang_node]"
    tier: fast
    note: "h = 1/16, d_p = h/2, mu = 4, t_f = 3 tau"
    checks:
      - metric: "E2_rel.alpha"
        target: {below: 0.04}
        basis: "first order: the velocity error within 20% of |w0| at h = 1/16 (E2_rel 0.04)"
  - name: drag_relaxation_bangbang_particle
    table: Drag between phases
    scene: drag_relaxation
    sets:
      - "domain.cells=[32,16]"
      - "interaction.scheme=bangbang_particle"
    test: "tests/engine/interaction/test_interaction.py::test_drag_relaxation_against_the_rigid_body_solution[bangbang_particle]"
    tier: fast
    note: "h = 1/16, d_p = h/2, mu = 4, t_f = 3 tau"
    checks:
      - metric: "E2_rel.alpha"
        target: {below: 0.04}
        basis: "first order: the velocity error within 20% of |w0| at h = 1/16 (E2_rel 0.04)"
  - name: drag_relaxation_svf_node
    table: Drag between phases
    scene: drag_relaxation
    sets:
      - "domain.cells=[32,16]"
      - "interaction.scheme=svf_node"
    test: "tests/engine/interaction/test_interaction.py::test_drag_relaxation_against_the_rigid_body_solution[svf_node]"
    tier: fast
    quick: true
    note: "h = 1/16, d_p = h/2, mu = 4, t_f = 3 tau"
    checks:
      - metric: "E2_rel.alpha"
        target: {below: 0.0004}
        basis: "the velocity error within 2% of |w0| at h = 1/16 (E2_rel 4e-4)"
  - name: drag_relaxation_svf_particle
    table: Drag between phases
    scene: drag_relaxation
    sets:
      - "domain.cells=[32,16]"
      - "interaction.scheme=svf_particle"
    test: "tests/engine/interaction/test_interaction.py::test_drag_relaxation_against_the_rigid_body_solution[svf_particle]"
    tier: fast
    note: "h = 1/16, d_p = h/2, mu = 4, t_f = 3 tau"
    checks:
      - metric: "E2_rel.alpha"
        target: {below: 0.0004}
        basis: "the velocity error within 2% of |w0| at h = 1/16 (E2_rel 4e-4)"
  - name: drag_relaxation_svf_capped
    table: Drag between phases
    scene: drag_relaxation
    sets:
      - "domain.cells=[32,16]"
      - "interaction.scheme=svf_capped"
    test: "tests/engine/interaction/test_interaction.py::test_drag_relaxation_against_the_rigid_body_solution[svf_capped]"
    tier: fast
    note: "h = 1/16, d_p = h/2, mu = 4, t_f = 3 tau"
    checks:
      - metric: "E2_rel.alpha"
        target: {below: 0.04}
        basis: "it does not converge (the cap keeps the reconstruction's deficit): bang-bang's 20% of |w0| at h = 1/16 is asked"
  - name: drag_fixed_stone
    table: Drag between phases
    scene: drag_fixed_stone
    test: "tests/engine/interaction/test_interaction.py::test_fixed_stone_terminal_velocity_at_every_stiffness[10.0]"
    tier: fast
    quick: true
    note: "svf_node, mu = 10 (x = 2e-3); the stiffer mu below are round-off"
    checks:
      - "terminal_velocity_error"
  - name: stone_static
    table: Seepage
    scene: stone_static
    test: "tests/engine/interaction/test_seepage.py::test_stone_static_pore_pressure_is_hydrostatic[svf_node]"
    tier: fast
    quick: true
    note: "svf_node, 16 x 32"
    checks:
      - "pore_pressure_error"
      - "max_saturation"
  - name: stone_static_bangbang
    table: Seepage
    scene: stone_static
    sets:
      - "interaction.scheme=bangbang_node"
    test: "tests/engine/interaction/test_seepage.py::test_stone_static_pore_pressure_is_hydrostatic[bangbang_node]"
    tier: verification
    checks:
      - "pore_pressure_error"
      - "max_saturation"
  - name: stone_static_n025
    table: Seepage
    scene: stone_static
    sets:
      - "phases.stone.porosity=0.25"
      - "interaction.porosity=0.25"
      - "interaction.hydraulic_conductivity=0.02"
    test: "tests/engine/interaction/test_seepage.py::test_stone_static_other_porosity"
    tier: verification
    note: "porosity 0.25, k = 0.02"
    checks:
      - "pore_pressure_error"
      - "max_saturation"
  - name: permeameter
    table: Seepage
    scene: permeameter
    test: "tests/engine/interaction/test_seepage.py::test_permeameter_drains_at_darcys_rate[svf_node]"
    tier: fast
    quick: true
    note: "svf_node, 16 x 32"
    checks:
      - "darcy_ratio"
      - "max_saturation"
      - "pressure_field_error"
      - "pressure_field_error_rows"
      - "pressure_field_error_within"
      - "pressure_field_error_stone"
      - "stone_expansion"
      - "stone_fill"
  - name: permeameter_bangbang
    table: Seepage
    scene: permeameter
    sets:
      - "interaction.scheme=bangbang_node"
    test: "tests/engine/interaction/test_seepage.py::test_permeameter_drains_at_darcys_rate[bangbang_node]"
    tier: verification
    checks:
      - "darcy_ratio"
      - "max_saturation"
      - "stone_expansion"
      - "stone_fill"
  - name: permeameter_fine
    table: Seepage
    scene: permeameter
    sets:
      - "domain.cells=[32,64]"
    test: "tests/engine/interaction/test_seepage.py::test_permeameter_fine[svf_node]"
    tier: verification
    note: "svf_node, 32 x 64"
    checks:
      - "darcy_ratio"
      - "max_saturation"
      - "pressure_field_error"
      - "pressure_field_error_rows"
      - "pressure_field_error_within"
      - "pressure_field_error_stone"
  - name: permeameter_fine_bangbang
    table: Seepage
    scene: permeameter
    sets:
      - "domain.cells=[32,64]"
      - "interaction.scheme=bangbang_node"
    test: "tests/engine/interaction/test_seepage.py::test_tension_cutoff_keeps_full_pores_full"
    tier: verification
    checks:
      - "darcy_ratio"
      - "max_saturation"
  - name: permeameter_n025
    table: Seepage
    scene: permeameter
    sets:
      - "phases.stone.porosity=0.25"
      - "interaction.porosity=0.25"
      - "interaction.hydraulic_conductivity=0.02"
    test: "tests/engine/interaction/test_seepage.py::test_permeameter_other_porosity_and_naive"
    tier: verification
    note: "porosity 0.25, k = 0.02"
    checks:
      - "darcy_ratio"
  - name: filter_stone
    table: Seepage
    scene: filter_stone
    test: "tests/engine/interaction/test_seepage.py::test_filter_stone_drains_at_darcys_rate"
    tier: verification
    note: "a dry stone wets and drains, svf_node, 32 x 32"
    checks:
      - "drainage_rate/darcy_rate"
      - "surface_flatness"
      - "pressure_scatter.water"
      - "pressure_field_error"
      - "pressure_field_error_rows"
      - "pressure_field_error_within"
      - "pressure_field_error_stone"
  - name: filter_stone_bangbang
    table: Seepage
    scene: filter_stone
    sets:
      - "interaction.scheme=bangbang_node"
    test: "tests/engine/interaction/test_seepage.py::test_filter_stone_bang_bang"
    tier: verification
    checks:
      - "drainage_rate/darcy_rate"
  - name: consolidation
    table: Seepage
    scene: consolidation
    test: "tests/engine/interaction/test_seepage.py::test_consolidation_follows_terzaghi"
    tier: verification
    note: "GIMP, 4 x 40 cells"
    checks:
      - "consolidation_error.0.05"
      - "consolidation_error.0.2"
      - "consolidation_error.0.5"
      - "settlement_error"
  - name: undrained_column
    table: Seepage
    scene: undrained_column
    sets:
      - "time.end=0.25"
    test: "tests/engine/interaction/test_seepage.py::test_undrained_column_carries_skempton_b"
    tier: fast
    quick: true
    note: "GIMP, 4 x 32 cells, closed top"
    checks:
      - "undrained_ratio"
  - name: permeameter_ppc2
    table: Seepage
    scene: permeameter
    sets:
      - "phases.water.particles_per_cell=2"
    test: "tests/engine/interaction/test_seepage.py::test_at_two_particles_a_cell_the_cut_off_banks_expansion_in_full_pores[svf_node]"
    tier: verification
    note: "svf_node, the water at 2 x 2 a cell: the bank (sandbox/engine/docs/seepage.md)"
    checks:
      - "darcy_ratio"
      - "stone_expansion"
      - "stone_fill"
      - "max_saturation"
  - name: permeameter_ppc2_bangbang
    table: Seepage
    scene: permeameter
    sets:
      - "phases.water.particles_per_cell=2"
      - "interaction.scheme=bangbang_node"
    test: "tests/engine/interaction/test_seepage.py::test_at_two_particles_a_cell_the_cut_off_banks_expansion_in_full_pores[bangbang_node]"
    tier: verification
    note: "bangbang_node, the water at 2 x 2 a cell: the bank (sandbox/engine/docs/seepage.md)"
    checks:
      - "darcy_ratio"
      - "stone_expansion"
      - "stone_fill"
      - "max_saturation"
  - name: drag_inside_bangbang_node
    table: Drag between phases
    scene: drag_relaxation_inside
    sets:
      - "domain.cells=[32,16]"
      - "interaction.scheme=bangbang_node"
    test: "tests/engine/interaction/test_interaction.py::test_svf_beats_bang_bang_by_far_inside[16]"
    tier: fast
    note: "h = 1/16"
    checks:
      - metric: "E2_rel.alpha"
        target: {below: 0.04}
        basis: "first order: the velocity error within 20% of |w0| at h = 1/16 (E2_rel 0.04)"
  - name: drag_inside_svf_node
    table: Drag between phases
    scene: drag_relaxation_inside
    sets:
      - "domain.cells=[32,16]"
      - "interaction.scheme=svf_node"
    test: "tests/engine/interaction/test_interaction.py::test_svf_beats_bang_bang_by_far_inside[16]"
    tier: fast
    note: "h = 1/16"
    checks:
      - metric: "E2_rel.alpha"
        target: {below: 1.0e-06}
        basis: "inside beta the fractions are uniform and SVF's exchange exact: what is left is the O(dt) splitting"
  - name: drag_relaxation_bangbang_node_h32
    table: Drag between phases
    scene: drag_relaxation
    sets:
      - "domain.cells=[64,32]"
      - "interaction.scheme=bangbang_node"
    test: "tests/engine/interaction/test_interaction.py::test_the_strip_sweeps_figures_are_the_pages[fine]"
    tier: verification
    note: "h = 1/32"
    checks:
      - metric: "E2_rel.alpha"
        target: {below: 0.01}
        basis: "first order: half of h = 1/16's error, 10% of |w0| (E2_rel 0.01)"
  - name: drag_relaxation_svf_node_h32
    table: Drag between phases
    scene: drag_relaxation
    sets:
      - "domain.cells=[64,32]"
      - "interaction.scheme=svf_node"
    test: "tests/engine/interaction/test_interaction.py::test_the_strip_sweeps_figures_are_the_pages[fine]"
    tier: verification
    note: "h = 1/32"
    checks:
      - metric: "E2_rel.alpha"
        target: {below: 2.5e-05}
        basis: "second order: a quarter of h = 1/16's error, 0.5% of |w0| (E2_rel 2.5e-5)"
  - name: drag_relaxation_svf_particle_h32
    table: Drag between phases
    scene: drag_relaxation
    sets:
      - "domain.cells=[64,32]"
      - "interaction.scheme=svf_particle"
    test: "tests/engine/interaction/test_interaction.py::test_particle_svf_converges_at_second_order_on_the_strip"
    tier: verification
    note: "h = 1/32"
    checks:
      - metric: "E2_rel.alpha"
        target: {below: 2.5e-05}
        basis: "second order: a quarter of h = 1/16's error, 0.5% of |w0| (E2_rel 2.5e-5)"
  - name: drag_fixed_stone_mu1e3
    table: Stiff drag
    scene: drag_fixed_stone
    sets:
      - "interaction.drag=1e3"
      - "time.end=0.05"
    test: "tests/engine/interaction/test_interaction.py::test_fixed_stone_terminal_velocity_at_every_stiffness[1000.0]"
    tier: fast
    note: "svf_node, mu = 1e3 (x = 0.2); 0.05 s is 50 tau or more"
    checks:
      - metric: "terminal_velocity_error"
        target: {below: 1.0e-12}
        basis: "the exponential integration holds the terminal velocity exactly at any stiffness: round-off only"
  - name: drag_fixed_stone_mu1e5
    table: Stiff drag
    scene: drag_fixed_stone
    sets:
      - "interaction.drag=1e5"
      - "time.end=0.05"
    test: "tests/engine/interaction/test_interaction.py::test_fixed_stone_terminal_velocity_at_every_stiffness[100000.0]"
    tier: fast
    note: "svf_node, mu = 1e5 (x = 20); 0.05 s is 50 tau or more"
    checks:
      - metric: "terminal_velocity_error"
        target: {below: 1.0e-12}
        basis: "the exponential integration holds the terminal velocity exactly at any stiffness: round-off only"
  - name: drag_fixed_stone_mu1e7
    table: Stiff drag
    scene: drag_fixed_stone
    sets:
      - "interaction.drag=1e7"
      - "time.end=0.05"
    test: "tests/engine/interaction/test_interaction.py::test_fixed_stone_terminal_velocity_at_every_stiffness[10000000.0]"
    tier: fast
    note: "svf_node, mu = 1e7 (x = 2e3); 0.05 s is 50 tau or more"
    checks:
      - metric: "terminal_velocity_error"
        target: {below: 1.0e-12}
        basis: "the exponential integration holds the terminal velocity exactly at any stiffness: round-off only"
  - name: permeameter_stiff
    table: Stiff drag
    scene: permeameter
    sets:
      - "interaction.hydraulic_conductivity=5e-5"
      - "time.end=0.6"
    test: "tests/engine/interaction/test_seepage.py::test_permeameter_stiff_drag_keeps_darcys_flux[svf_node]"
    tier: fast
    note: "svf_node, k = 5e-5: x = dt n g / k = 2.9"
    checks:
      - "darcy_flux_ratio"
  - name: permeameter_stiff_bangbang
    table: Stiff drag
    scene: permeameter
    sets:
      - "interaction.hydraulic_conductivity=5e-5"
      - "time.end=0.6"
      - "interaction.scheme=bangbang_node"
    test: "tests/engine/interaction/test_seepage.py::test_permeameter_stiff_drag_keeps_darcys_flux[bangbang_node]"
    tier: verification
    note: "bangbang_node, k = 5e-5: x = dt n g / k = 2.9"
    checks:
      - "darcy_flux_ratio"
  - name: cantilever
    table: Anti-locking
    scene: cantilever
    test: "tests/engine/test_antilocking.py::test_cantilever_locks_without_and_bends_with_anti_locking"
    tier: verification
    note: "nu = 0.49, locked: the test also asks the ratio below 0.75"
    checks:
      - metric: "tip_deflection_ratio"
        target: {below: 0.7}
        basis: "the lock: a locked beam bends less than 0.7 of the beam theory's deflection"
      - metric: "tip_deflection_ratio_eb"
        target: {below: 0.7}
        basis: "the lock: a locked beam bends less than 0.7 of the beam theory's deflection"
  - name: cantilever_cell
    table: Anti-locking
    scene: cantilever
    sets:
      - "anti_locking=true"
      - "anti_locking_method=cell_average"
    test: "tests/engine/test_antilocking.py::test_cantilever_locks_without_and_bends_with_anti_locking"
    tier: verification
    note: "nu = 0.49"
    checks:
      - "tip_deflection_ratio"
      - "tip_deflection_ratio_eb"
  - name: cantilever_jbar
    table: Anti-locking
    scene: cantilever
    sets:
      - "anti_locking=true"
      - "anti_locking_method=jbar"
    test: "tests/engine/test_antilocking.py::test_cantilever_jbar"
    tier: verification
    note: "nu = 0.49"
    checks:
      - "tip_deflection_ratio"
      - "tip_deflection_ratio_eb"
  - name: cantilever_bbar
    table: Anti-locking
    scene: cantilever
    sets:
      - "anti_locking=true"
      - "anti_locking_method=bbar"
    test: "tests/engine/test_antilocking.py::test_cantilever_bbar[0.49]"
    tier: verification
    note: "nu = 0.49"
    checks:
      - "tip_deflection_ratio"
      - "tip_deflection_ratio_eb"
  - name: cantilever_nu0499
    table: Anti-locking
    scene: cantilever
    sets:
      - "phases.beam.material.bulk_modulus=1666666.67"
      - "phases.beam.material.shear_modulus=3335.557"
    test: "tests/engine/test_antilocking.py::test_cantilever_other_poisson_ratios[0.499]"
    tier: verification
    note: "nu = 0.499, locked: the test also asks the ratio below 0.3"
    checks:
      - metric: "tip_deflection_ratio"
        target: {below: 0.7}
        basis: "the lock: a locked beam bends less than 0.7 of the beam theory's deflection"
      - metric: "tip_deflection_ratio_eb"
        target: {below: 0.7}
        basis: "the lock: a locked beam bends less than 0.7 of the beam theory's deflection"
  - name: cantilever_nu0499_cell
    table: Anti-locking
    scene: cantilever
    sets:
      - "phases.beam.material.bulk_modulus=1666666.67"
      - "phases.beam.material.shear_modulus=3335.557"
      - "anti_locking=true"
      - "anti_locking_method=cell_average"
    test: "tests/engine/test_antilocking.py::test_cantilever_other_poisson_ratios[0.499]"
    tier: verification
    note: "nu = 0.499"
    checks:
      - "tip_deflection_ratio"
      - "tip_deflection_ratio_eb"
  - name: cantilever_nu0499_jbar
    table: Anti-locking
    scene: cantilever
    sets:
      - "phases.beam.material.bulk_modulus=1666666.67"
      - "phases.beam.material.shear_modulus=3335.557"
      - "anti_locking=true"
      - "anti_locking_method=jbar"
    test: "tests/engine/test_antilocking.py::test_cantilever_other_poisson_ratios[0.499]"
    tier: verification
    note: "nu = 0.499"
    checks:
      - "tip_deflection_ratio"
      - "tip_deflection_ratio_eb"
  - name: cantilever_nu0499_bbar
    table: Anti-locking
    scene: cantilever
    sets:
      - "phases.beam.material.bulk_modulus=1666666.67"
      - "phases.beam.material.shear_modulus=3335.557"
      - "anti_locking=true"
      - "anti_locking_method=bbar"
    test: "tests/engine/test_antilocking.py::test_cantilever_bbar[0.499]"
    tier: verification
    note: "nu = 0.499"
    checks:
      - "tip_deflection_ratio"
      - "tip_deflection_ratio_eb"
  - name: cantilever_nu03
    table: Anti-locking
    scene: cantilever
    sets:
      - "phases.beam.material.bulk_modulus=8333.333"
      - "phases.beam.material.shear_modulus=3846.154"
    test: "tests/engine/test_antilocking.py::test_cantilever_other_poisson_ratios[0.3]"
    tier: verification
    note: "nu = 0.3"
    checks:
      - metric: "tip_deflection_ratio"
        basis: "at nu = 0.3 linear hats do not lock: within 3% of Timoshenko with anti-locking off too"
      - "tip_deflection_ratio_eb"
  - name: cantilever_nu03_cell
    table: Anti-locking
    scene: cantilever
    sets:
      - "phases.beam.material.bulk_modulus=8333.333"
      - "phases.beam.material.shear_modulus=3846.154"
      - "anti_locking=true"
      - "anti_locking_method=cell_average"
    test: "tests/engine/test_antilocking.py::test_cantilever_other_poisson_ratios[0.3]"
    tier: verification
    note: "nu = 0.3"
    checks:
      - "tip_deflection_ratio"
      - "tip_deflection_ratio_eb"
  - name: cantilever_nu03_jbar
    table: Anti-locking
    scene: cantilever
    sets:
      - "phases.beam.material.bulk_modulus=8333.333"
      - "phases.beam.material.shear_modulus=3846.154"
      - "anti_locking=true"
      - "anti_locking_method=jbar"
    test: "tests/engine/test_antilocking.py::test_cantilever_other_poisson_ratios[0.3]"
    tier: verification
    note: "nu = 0.3"
    checks:
      - "tip_deflection_ratio"
      - "tip_deflection_ratio_eb"
  - name: leveling
    table: Anti-locking
    scene: leveling
    test: "tests/engine/test_antilocking.py::test_stiff_fluid_freezes_without_and_levels_with_anti_locking[0.0]"
    tier: verification
    note: "t = 12; the test also asks the slope above the yield slope"
    checks:
      - metric: "surface_slope"
        target: {above: 0.077}
        basis: "the lock: the slope stays above 0.077 of the initial slope, the most the yield stress holds (4 tau_y / (rho g W))"
  - name: leveling_cell
    table: Anti-locking
    scene: leveling
    sets:
      - "anti_locking=true"
      - "anti_locking_method=cell_average"
    test: "tests/engine/test_antilocking.py::test_stiff_fluid_freezes_without_and_levels_with_anti_locking[0.0]"
    tier: verification
    note: "t = 12"
    checks:
      - metric: "surface_slope"
        target: {below: 0.077}
        basis: "it levels to 0.077 of the initial slope, the most the yield stress holds (4 tau_y / (rho g W)), or flatter"
      - metric: "residual_speed"
        target: {below: 0.0074}
        basis: "at rest: under 1% of the wave speed sqrt(g H), H = 0.55 the deepest initial fluid"
  - name: leveling_jbar
    table: Anti-locking
    scene: leveling
    sets:
      - "anti_locking=true"
      - "anti_locking_method=jbar"
    test: "tests/engine/test_antilocking.py::test_stiff_fluid_freezes_without_and_levels_with_anti_locking[0.0]"
    tier: verification
    note: "t = 12"
    checks:
      - metric: "surface_slope"
        target: {below: 0.077}
        basis: "it levels to 0.077 of the initial slope, the most the yield stress holds (4 tau_y / (rho g W)), or flatter"
      - metric: "residual_speed"
        target: {below: 0.0074}
        basis: "at rest: under 1% of the wave speed sqrt(g H), H = 0.55 the deepest initial fluid"
  - name: leveling_jitter
    table: Anti-locking
    scene: leveling
    sets:
      - "numerics.seed_jitter=0.2"
    test: "tests/engine/test_antilocking.py::test_stiff_fluid_freezes_without_and_levels_with_anti_locking[0.2]"
    tier: verification
    note: "seed jitter 0.2"
    checks:
      - metric: "surface_slope"
        target: {above: 0.077}
        basis: "the lock: the slope stays above 0.077 of the initial slope, the most the yield stress holds (4 tau_y / (rho g W))"
  - name: leveling_jitter_cell
    table: Anti-locking
    scene: leveling
    sets:
      - "numerics.seed_jitter=0.2"
      - "anti_locking=true"
      - "anti_locking_method=cell_average"
    test: "tests/engine/test_antilocking.py::test_stiff_fluid_freezes_without_and_levels_with_anti_locking[0.2]"
    tier: verification
    note: "seed jitter 0.2"
    checks:
      - metric: "surface_slope"
        target: {below: 0.077}
        basis: "it levels to 0.077 of the initial slope, the most the yield stress holds (4 tau_y / (rho g W)), or flatter"
      - metric: "residual_speed"
        target: {below: 0.0074}
        basis: "at rest: under 1% of the wave speed sqrt(g H), H = 0.55 the deepest initial fluid"
  - name: leveling_jitter_jbar
    table: Anti-locking
    scene: leveling
    sets:
      - "numerics.seed_jitter=0.2"
      - "anti_locking=true"
      - "anti_locking_method=jbar"
    test: "tests/engine/test_antilocking.py::test_stiff_fluid_freezes_without_and_levels_with_anti_locking[0.2]"
    tier: verification
    note: "seed jitter 0.2"
    checks:
      - metric: "surface_slope"
        target: {below: 0.077}
        basis: "it levels to 0.077 of the initial slope, the most the yield stress holds (4 tau_y / (rho g W)), or flatter"
      - metric: "residual_speed"
        target: {below: 0.0074}
        basis: "at rest: under 1% of the wave speed sqrt(g H), H = 0.55 the deepest initial fluid"
  - name: leveling_water
    table: Anti-locking
    scene: leveling_water
    sets:
      - "time.end=4"
    test: "tests/engine/test_antilocking.py::test_pure_pressure_fluid_levels_either_way"
    tier: verification
    note: "plain water, t = 4"
    checks:
      - metric: "surface_slope"
        target: {below: 0.05}
        basis: "water levels: the tilt left across the width under one particle spacing, (h / 2) / 0.3 = 0.052"
      - metric: "residual_speed"
        target: {below: 0.0074}
        basis: "at rest: under 1% of the wave speed sqrt(g H), H = 0.55 the deepest initial fluid"
  - name: leveling_water_cell
    table: Anti-locking
    scene: leveling_water
    sets:
      - "time.end=4"
      - "anti_locking=true"
      - "anti_locking_method=cell_average"
    test: "tests/engine/test_antilocking.py::test_pure_pressure_fluid_levels_either_way"
    tier: verification
    note: "plain water, t = 4"
    checks:
      - metric: "surface_slope"
        target: {below: 0.05}
        basis: "water levels: the tilt left across the width under one particle spacing, (h / 2) / 0.3 = 0.052"
      - metric: "residual_speed"
        target: {below: 0.0074}
        basis: "at rest: under 1% of the wave speed sqrt(g H), H = 0.55 the deepest initial fluid"
  - name: hydrostatic_column_cell
    table: Anti-locking
    scene: hydrostatic_column
    sets:
      - "anti_locking=true"
      - "anti_locking_method=cell_average"
    test: "tests/engine/test_antilocking.py::test_cell_average_leaves_a_regular_columns_noise"
    tier: verification
    note: "one pressure per cell against one that varies within it"
    checks:
      - "pressure_noise"
  - name: hydrostatic_column_jbar
    table: Anti-locking
    scene: hydrostatic_column
    sets:
      - "anti_locking=true"
      - "anti_locking_method=jbar"
    test: "tests/engine/test_antilocking.py::test_jbar_halves_the_pressure_noise_of_a_regular_column"
    tier: fast
    checks:
      - "pressure_noise"
  - name: hydrostatic_quadratic
    table: Anti-locking
    scene: hydrostatic_column
    sets:
      - "numerics.shape=quadratic"
    test: "tests/engine/test_antilocking.py::test_cell_average_cuts_the_pressure_noise_on_quadratic_splines"
    tier: fast
    note: "quadratic B-splines"
    checks:
      - "pressure_noise"
  - name: hydrostatic_quadratic_cell
    table: Anti-locking
    scene: hydrostatic_column
    sets:
      - "numerics.shape=quadratic"
      - "anti_locking=true"
      - "anti_locking_method=cell_average"
    test: "tests/engine/test_antilocking.py::test_cell_average_cuts_the_pressure_noise_on_quadratic_splines"
    tier: fast
    note: "the test also asks it below 0.75 of off"
    checks:
      - "pressure_noise"
  - name: hydrostatic_quadratic_jbar
    table: Anti-locking
    scene: hydrostatic_column
    sets:
      - "numerics.shape=quadratic"
      - "anti_locking=true"
      - "anti_locking_method=jbar"
    test: "tests/engine/test_antilocking.py::test_jbar_cuts_the_pressure_noise_on_quadratic_splines"
    tier: verification
    checks:
      - "pressure_noise"
  - name: hydrostatic_quadratic_smooth
    table: Anti-locking
    scene: hydrostatic_column
    sets:
      - "numerics.shape=quadratic"
      - "anti_locking=true"
      - "anti_locking_method=smoothed"
    test: "tests/engine/test_antilocking.py::test_smooth_halves_the_pressure_noise_on_quadratic_splines"
    tier: fast
    note: "the test also asks it below half of off"
    checks:
      - "pressure_noise"
  - name: hydrostatic_jitter_cell
    table: Anti-locking
    scene: hydrostatic_column
    sets:
      - "numerics.seed_jitter=0.2"
      - "time.end=6"
      - "anti_locking=true"
      - "anti_locking_method=cell_average"
    test: "tests/engine/test_antilocking.py::test_jittered_column_stays_finite_and_nearly_still[cell]"
    tier: verification
    note: "seed jitter 0.2, t = 6"
    checks:
      - metric: "residual_speed"
        target: {below: 0.031}
        basis: "at rest: under 1% of the wave speed sqrt(g H) = 3.13, H = 1"
  - name: hydrostatic_jitter_jbar
    table: Anti-locking
    scene: hydrostatic_column
    sets:
      - "numerics.seed_jitter=0.2"
      - "time.end=6"
      - "anti_locking=true"
      - "anti_locking_method=jbar"
    test: "tests/engine/test_antilocking.py::test_jittered_column_stays_finite_and_nearly_still[jbar]"
    tier: verification
    note: "seed jitter 0.2, t = 6"
    checks:
      - metric: "residual_speed"
        target: {below: 0.031}
        basis: "at rest: under 1% of the wave speed sqrt(g H) = 3.13, H = 1"
  - name: hydrostatic_jitter_smooth
    table: Anti-locking
    scene: hydrostatic_column
    sets:
      - "numerics.seed_jitter=0.2"
      - "time.end=6"
      - "anti_locking=true"
      - "anti_locking_method=smoothed"
    test: "tests/engine/test_antilocking.py::test_jittered_column_stays_finite_and_nearly_still[smooth]"
    tier: verification
    note: "seed jitter 0.2, t = 6"
    checks:
      - metric: "residual_speed"
        target: {below: 0.031}
        basis: "at rest: under 1% of the wave speed sqrt(g H) = 3.13, H = 1"
  - name: filter_stone_cell
    table: Anti-locking
    scene: filter_stone
    sets:
      - "anti_locking=true"
      - "anti_locking_method=cell_average"
    test: "tests/engine/test_antilocking.py::test_filter_stone_drains_at_darcys_rate_with_an_even_front[cell]"
    tier: verification
    note: "32 x 32"
    checks:
      - "drainage_rate/darcy_rate"
      - "surface_flatness"
      - "pressure_scatter.water"
      - "pressure_field_error"
  - name: filter_stone_jbar
    table: Anti-locking
    scene: filter_stone
    sets:
      - "anti_locking=true"
      - "anti_locking_method=jbar"
    test: "tests/engine/test_antilocking.py::test_filter_stone_drains_at_darcys_rate_with_an_even_front[jbar]"
    tier: verification
    note: "32 x 32"
    checks:
      - "drainage_rate/darcy_rate"
      - "surface_flatness"
      - "pressure_scatter.water"
      - "pressure_field_error"
  - name: dam_break_cell
    table: Pressure metrics
    scene: dam_break
    sets:
      - "anti_locking=true"
      - "anti_locking_method=cell_average"
    test: "tests/engine/test_antilocking.py::test_cell_average_and_jbar_cut_the_dam_breaks_scatter_a_little[cell]"
    tier: verification
    note: "64 x 40, t = 0.33 to 0.6"
    checks:
      - "pressure_scatter.water"
  - name: dam_break_jbar
    table: Pressure metrics
    scene: dam_break
    sets:
      - "anti_locking=true"
      - "anti_locking_method=jbar"
    test: "tests/engine/test_antilocking.py::test_cell_average_and_jbar_cut_the_dam_breaks_scatter_a_little[jbar]"
    tier: verification
    note: "64 x 40, t = 0.33 to 0.6"
    checks:
      - "pressure_scatter.water"
  - name: dam_break_smooth
    table: Pressure metrics
    scene: dam_break
    sets:
      - "anti_locking=true"
      - "anti_locking_method=smoothed"
    test: "tests/engine/test_antilocking.py::test_smooth_cuts_the_dam_breaks_pressure_scatter_and_keeps_its_front"
    tier: fast
    note: "64 x 40, t = 0.33 to 0.6"
    checks:
      - "pressure_scatter.water"
      - "front_error_raw"
  - name: filter_stone_smooth
    table: Pressure metrics
    scene: filter_stone
    sets:
      - "anti_locking=true"
      - "anti_locking_method=smoothed"
    test: "tests/engine/test_antilocking.py::test_smooth_filter_stone_pressure_follows_the_seepage_solution"
    tier: verification
    note: "32 x 32, t = 2 to 4"
    checks:
      - "pressure_field_error"
      - "pressure_field_error_rows"
      - "pressure_field_error_within"
      - "pressure_field_error_stone"
      - "pressure_scatter.water"
      - "drainage_rate/darcy_rate"
      - "max_saturation"
  - name: permeameter_cell
    table: Pressure metrics
    scene: permeameter
    sets:
      - "anti_locking=true"
      - "anti_locking_method=cell_average"
    test: "tests/engine/interaction/test_seepage.py::test_permeameter_pressure_field_with_anti_locking[coarse-cell]"
    tier: verification
    note: "16 x 32"
    checks:
      - "pressure_field_error"
      - "pressure_field_error_rows"
      - "pressure_field_error_within"
      - "pressure_field_error_stone"
      - "darcy_ratio"
      - "max_saturation"
  - name: permeameter_smooth
    table: Pressure metrics
    scene: permeameter
    sets:
      - "anti_locking=true"
      - "anti_locking_method=smoothed"
    test: "tests/engine/interaction/test_seepage.py::test_permeameter_pressure_field_with_anti_locking[coarse-smooth]"
    tier: verification
    note: "16 x 32"
    checks:
      - "pressure_field_error"
      - "pressure_field_error_rows"
      - "pressure_field_error_within"
      - "pressure_field_error_stone"
      - "darcy_ratio"
      - "max_saturation"
  - name: permeameter_fine_cell
    table: Pressure metrics
    scene: permeameter
    sets:
      - "domain.cells=[32,64]"
      - "anti_locking=true"
      - "anti_locking_method=cell_average"
    test: "tests/engine/interaction/test_seepage.py::test_permeameter_pressure_field_with_anti_locking[fine-cell]"
    tier: verification
    note: "32 x 64"
    checks:
      - "pressure_field_error"
      - "pressure_field_error_rows"
      - "pressure_field_error_within"
      - "pressure_field_error_stone"
      - "darcy_ratio"
      - "max_saturation"
  - name: permeameter_fine_smooth
    table: Pressure metrics
    scene: permeameter
    sets:
      - "domain.cells=[32,64]"
      - "anti_locking=true"
      - "anti_locking_method=smoothed"
    test: "tests/engine/interaction/test_seepage.py::test_permeameter_pressure_field_with_anti_locking[fine-smooth]"
    tier: verification
    note: "32 x 64"
    checks:
      - "pressure_field_error"
      - "pressure_field_error_rows"
      - "pressure_field_error_within"
      - "pressure_field_error_stone"
      - "darcy_ratio"
      - "max_saturation"
  - name: filter_stone_jitter
    table: Anti-locking
    scene: filter_stone
    sets:
      - "numerics.seed_jitter=0.3"
    test: "tests/engine/test_antilocking.py::test_filter_stone_with_jittered_particles[off]"
    tier: verification
    note: "32 x 32, seed jitter 0.3"
    checks:
      - "drainage_rate/darcy_rate"
      - "penetration_spread"
      - "surface_flatness"
  - name: filter_stone_jitter_cell
    table: Anti-locking
    scene: filter_stone
    sets:
      - "numerics.seed_jitter=0.3"
      - "anti_locking=true"
      - "anti_locking_method=cell_average"
    test: "tests/engine/test_antilocking.py::test_filter_stone_with_jittered_particles[cell]"
    tier: verification
    note: "32 x 32, seed jitter 0.3"
    checks:
      - "drainage_rate/darcy_rate"
      - "penetration_spread"
      - "surface_flatness"
  - name: filter_stone_jitter_jbar
    table: Anti-locking
    scene: filter_stone
    sets:
      - "numerics.seed_jitter=0.3"
      - "anti_locking=true"
      - "anti_locking_method=jbar"
    test: "tests/engine/test_antilocking.py::test_filter_stone_with_jittered_particles[jbar]"
    tier: verification
    note: "32 x 32, seed jitter 0.3"
    checks:
      - "drainage_rate/darcy_rate"
      - "penetration_spread"
      - "surface_flatness"
  - name: earth_dam_cell
    table: Pressure metrics
    scene: earth_dam
    sets:
      - "anti_locking=true"
      - "anti_locking_method=cell_average"
    test: "tests/engine/test_antilocking.py::test_anti_locking_lowers_the_earth_dams_scatter[cell]"
    tier: verification
    note: "72 x 24, t = 7 to 14"
    checks:
      - "pressure_scatter.water"
  - name: earth_dam_on
    table: Pressure metrics
    scene: earth_dam
    sets:
      - "anti_locking=true"
    test: "tests/engine/test_antilocking.py::test_anti_locking_lowers_the_earth_dams_scatter[on]"
    tier: verification
    note: "72 x 24, t = 7 to 14; auto: smooth for the water, cell for the soil"
    checks:
      - "pressure_scatter.water"
  - name: filter_stone_fine
    table: Pressure metrics
    scene: filter_stone
    sets:
      - "domain.cells=[64,64]"
    test: "tests/engine/test_antilocking.py::test_filter_stone_pressure_on_a_finer_grid[off]"
    tier: verification
    note: "64 x 64"
    checks:
      - "pressure_field_error"
      - "pressure_field_error_rows"
      - "pressure_field_error_within"
      - "pressure_field_error_stone"
      - "pressure_scatter.water"
      - "max_saturation"
  - name: filter_stone_fine_cell
    table: Pressure metrics
    scene: filter_stone
    sets:
      - "domain.cells=[64,64]"
      - "anti_locking=true"
      - "anti_locking_method=cell_average"
    test: "tests/engine/test_antilocking.py::test_filter_stone_pressure_on_a_finer_grid[cell]"
    tier: verification
    note: "64 x 64"
    checks:
      - "pressure_field_error"
      - "pressure_field_error_rows"
      - "pressure_field_error_within"
      - "pressure_field_error_stone"
      - "pressure_scatter.water"
      - "max_saturation"
  - name: filter_stone_fine_smooth
    table: Pressure metrics
    scene: filter_stone
    sets:
      - "domain.cells=[64,64]"
      - "anti_locking=true"
      - "anti_locking_method=smoothed"
    test: "tests/engine/test_antilocking.py::test_filter_stone_pressure_on_a_finer_grid[smooth]"
    tier: verification
    note: "64 x 64"
    checks:
      - "pressure_field_error"
      - "pressure_field_error_rows"
      - "pressure_field_error_within"
      - "pressure_field_error_stone"
      - "pressure_scatter.water"
      - "max_saturation"
  - name: earth_dam
    table: Showcase scenes
    scene: earth_dam
    test: "tests/scenes/test_showcase.py::test_earth_dam_as_shipped"
    tier: verification
    note: "72 x 24 cells, t = 14, settled before the water arrives (initial.geostatic)"
    checks:
      - "front_time.25"
      - "front_time.50"
      - "front_time.75"
      - "breakthrough_time"
      - metric: "toe_displacement"
        record: any
        source: how far the wetted face's toe moves out
        basis: "the wetted face sloughs: no analytic reference; a change either way is a finding"
      - metric: "crest_settlement"
        record: any
        source: how far the crest settles as the face sloughs
        basis: "the wetted face sloughs: no analytic reference; a change either way is a finding"
      - "pressure_scatter.water"
  - name: earth_dam_dry
    table: Showcase scenes
    scene: earth_dam
    sets:
      - "phases.water.bodies=[{shape: box, min: [0.0, 0.0], max: [0.05, 0.05]}]"
    test: "tests/scenes/test_showcase.py::test_earth_dam_as_shipped"
    tier: verification
    note: "the same embankment dry: cohesion 0.02 alone holds it"
    checks:
      - "toe_displacement"
      - "crest_settlement"
  - name: rain_slope
    table: Showcase scenes
    scene: rain_slope
    test: "tests/scenes/test_showcase.py::test_rain_slope_as_shipped"
    tier: verification
    note: "72 x 30 cells, t = 16, a rain of 0.02 per second"
    checks:
      - "infiltration_time.50"
      - "infiltration_time.90"
      - metric: "slide_displacement"
        record: any
        source: how far the wetted face slides out
        basis: "the wetted face slides: no analytic reference; a change either way is a finding"
  - name: rain_slope_dry
    table: Showcase scenes
    scene: rain_slope
    sets:
      - "phases.rain.emit.end=0"
      - "phases.rain.bodies=[{shape: box, min: [2.9, 1.0], max: [2.92, 1.02]}]"
    test: "tests/scenes/test_showcase.py::test_rain_slope_as_shipped"
    tier: verification
    note: "no rain"
    checks:
      - "slide_displacement"
