"""The base layer every package may import: strict parameter schemas (:mod:`.schema`), input and
solver errors that name the field (:mod:`.errors`) and the unit-suffix scheme of result files
(:mod:`.units`). Standard library only: importing it pulls in no package's physics (no numpy, no
Exudyn), so ``irregularities`` and the scenario modules use it without loading the bridge code."""
