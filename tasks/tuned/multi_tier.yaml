# Tuned values for tasks/multi_tier.yaml (`--set-file`): candidate 6 of the 12-candidate
# study in docs/tuning.md (tuning seeds 1..2), as that page gives them. The rectangle is
# the task's (Fig. 5.6), its step under twice the 3.5 mm clearance.
behaviours.wall_sweep.params.speed: 50.04 mm/s
states.search.states.search_initialisation.behaviour.params.speed: 38.89 mm/s
states.search.states.rectangular_search.behaviour.params.speed: 25.67 mm/s
states.search.states.rectangular_search.behaviour.params.step: 5.7 mm
