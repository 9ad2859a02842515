# Paper figures from the catalog: one rule per figure, whose prerequisites are its script, the
# shared paths.py, data.py, plotting.py and style file, and the catalog files that figure reads,
# so a second `make` with nothing changed does nothing and `make -j2` is safe (each recipe writes
# its own files).
# Called by the top-level `make figures` with PYTHON set to the project's venv (absolute path).
PYTHON  ?= ../.venv/bin/python
CATALOG ?= ../catalog
OUT     := out
RUN      = SOURCE_DATE_EPOCH=0 $(PYTHON) $< --out $(OUT) --catalog $(CATALOG)

COMMON   := paths.py data.py plotting.py granflow.mplstyle
INDEX    := $(wildcard $(CATALOG)/index.json)
FIELDS   := $(wildcard $(CATALOG)/dem_fields/*.nc)
SNAPS    := $(wildcard $(CATALOG)/dem_snapshot/*.nc)
CALS     := $(wildcard $(CATALOG)/calibration/*.nc)
SOLVERS  := $(wildcard $(CATALOG)/solver/*.nc)

CHUTE_FIGS  := fig01_chute_velocity
SNAP_FIGS   := fig02_planar_geometries fig10_chute_snapshots
PLANAR_FIGS := fig03_stress_ratios fig08_normal_stress_differences
CAL_FIGS    := fig04_mu1 fig05_mu2 fig06_mu3 fig07_theta_anisotropy fig09_n1_n2_combinations
# The solver figures skip themselves (no file) while the catalog has no solver entry; they join
# `all` only once it has one, so that `make` stays a no-op until then.
SOLVER_FIGS := fig11_transverse_velocity fig12_vx_and_I fig13_pressure_normal_stress \
               fig14_shear_stress_ratios figS1_transverse_variants
THETA_FIGS  := fig_theta_closure
FIGS := $(CHUTE_FIGS) $(SNAP_FIGS) $(PLANAR_FIGS) $(CAL_FIGS) $(if $(SOLVERS),$(SOLVER_FIGS) $(THETA_FIGS))
OUTPUTS := $(foreach f,$(FIGS),$(OUT)/$(f).png $(OUT)/$(f).pdf)

.PHONY: all figures report grid-study free-surface theta-closure theta-sensitivity help
all: $(OUTPUTS) $(OUT)/REPORT.md  ## every figure (PNG and PDF) and REPORT.md
	@$(if $(SOLVERS),true,echo "paper_figures: no solver entry in $(CATALOG): figures 11-14 and S1 not drawn")

figures: $(OUTPUTS)  ## the figures only

report: $(OUT)/REPORT.md  ## REPORT.md only

help:  ## list the targets
	@grep -E '^[a-zA-Z-]+:.*## ' $(MAKEFILE_LIST) | awk -F':.*## ' '{printf "  %-11s %s\n", $$1, $$2}'

# One recipe writes both files of a figure (a pattern rule with two targets is grouped).
$(OUT)/%.png $(OUT)/%.pdf: %.py $(COMMON) | $(OUT)
	$(RUN)

# What each figure reads from the catalog.
$(foreach f,$(CHUTE_FIGS),$(OUT)/$(f).png $(OUT)/$(f).pdf): $(INDEX) $(FIELDS)
$(foreach f,$(SNAP_FIGS),$(OUT)/$(f).png $(OUT)/$(f).pdf): $(INDEX) $(SNAPS)
$(foreach f,$(PLANAR_FIGS),$(OUT)/$(f).png $(OUT)/$(f).pdf): $(INDEX) $(FIELDS)
$(foreach f,$(CAL_FIGS),$(OUT)/$(f).png $(OUT)/$(f).pdf): $(INDEX) $(FIELDS) $(CALS)
$(foreach f,$(SOLVER_FIGS) $(THETA_FIGS),$(OUT)/$(f).png $(OUT)/$(f).pdf): $(INDEX) $(FIELDS) $(SOLVERS)
$(OUT)/figS1_transverse_variants.png $(OUT)/figS1_transverse_variants.pdf: fig11_transverse_velocity.py

# REPORT.md shows the grid study where out/ holds one of the current entries (else it says how
# to make one).  The study is no prerequisite: new solver entries would otherwise rerun it
# (over an hour) in `make figures`; `make grid-study` rewrites the report after it.
$(OUT)/REPORT.md: report.py report_free_surface.py report_theta_closure.py grid_study.py $(COMMON) $(INDEX) $(FIELDS) $(CALS) $(SOLVERS) | $(OUT)
	$(RUN)

# The solver's vortex on finer grids, for REPORT.md, on request: it solves the own-calibration
# second-order cases again on 2x and 4x finer grids (tens of minutes to over an hour on 2
# cores); the report drops a study of other inputs.
grid-study: $(OUT)/grid_study.json  ## the solver's vortex on finer grids (long), then REPORT.md
	rm -f $(OUT)/REPORT.md
	$(MAKE) report

$(OUT)/grid_study.json: grid_study.py $(COMMON) \
                        $(wildcard $(CATALOG)/solver/solver_second_order_*.nc) | $(OUT)
	$(RUN)

# The free-surface tables for REPORT.md, on request (about 8 and 12 cpu-minutes): solves of the
# chute under a traction-free top, per angle and variant, and one ingredient changed at a time.
free-surface: | $(OUT)  ## the free-surface tables (about 20 cpu-minutes), then REPORT.md
	cd .. && $(abspath $(PYTHON)) analysis/free_surface_chute.py --json paper_figures/$(OUT)/free_surface_chute.json
	cd .. && $(abspath $(PYTHON)) analysis/free_surface_ingredients.py --json paper_figures/$(OUT)/free_surface_ingredients.json
	rm -f $(OUT)/REPORT.md
	$(MAKE) report

# The Theta closures on the planar runs for REPORT.md, on request (about 20 cpu-seconds); the
# chute table is read from the Theta-closure solver entries.
theta-closure: | $(OUT)  ## the planar Theta-closure table (about 20 cpu-seconds), then REPORT.md
	cd .. && $(abspath $(PYTHON)) analysis/theta_closure.py --json paper_figures/$(OUT)/theta_closure.json
	rm -f $(OUT)/REPORT.md
	$(MAKE) report

# The tolerance on Theta for REPORT.md, on request (about 8 cpu-minutes): the DEM-Theta
# baseline solved again with ln Theta offset, per angle, region and sign.
theta-sensitivity: | $(OUT)  ## the tolerance on Theta (about 8 cpu-minutes), then REPORT.md
	cd .. && $(abspath $(PYTHON)) analysis/theta_sensitivity.py --json paper_figures/$(OUT)/theta_sensitivity.json
	rm -f $(OUT)/REPORT.md
	$(MAKE) report

$(OUT):
	mkdir -p $@
