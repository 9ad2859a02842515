# Per-figure rules: each figure depends on its script and the catalog data it reads.
# Called by the top-level `make figures` with PYTHON set to the project's venv.
PYTHON ?= ../.venv/bin/python
OUT    := out
SCRIPTS := $(sort $(wildcard fig[0-9][0-9]_*.py))
FIGS    := $(patsubst %.py,$(OUT)/%.png,$(SCRIPTS))

.PHONY: all
all: $(FIGS)
	@if [ -z "$(SCRIPTS)" ]; then echo "paper_figures: no figure scripts yet (nothing to render)"; fi

$(OUT)/%.png: %.py $(wildcard ../catalog/*.nc) ../catalog/index.yaml | $(OUT)
	SOURCE_DATE_EPOCH=0 $(PYTHON) $< --out $(OUT)

$(OUT):
	mkdir -p $@

../catalog/index.yaml:
	@true
