#!/usr/bin/env bash
# Mutation testing (mutmut) of the modules that implement the paper's equations.
#
#   tools/mutation.sh [GROUP ...]      mutmut groups: smc metrics control trajectory dynamics
#                                      network learner parts; kernel groups: kernels-fast
#                                      kernels-filter; the C library: c-learner c-law (default: all)
#
# Each mutmut group runs in a scratch copy of the repository (mutmut's own configuration is
# written into the copy's pyproject.toml), mutating only the group's modules and running only the
# tests that exercise them (the shared CPU is slow); string mutants (error messages) are left out,
# the tests aim at the equations. The survivors and the score per module go to
# docs/mutation/GROUP.txt; docs/mutation.md discusses them. Needs the `mutation` extra
# (pip install -e ".[mutation]"). mutmut skips decorated functions, so the numba kernels
# (control/_fast.py, trajectory/_filter.py) are the kernel groups: their module and tests go to
# tools/mutate_kernels.py, which runs in this checkout (the kernels as Python, the mutants
# defined in memory) and writes docs/mutation/GROUP.txt too, trying the mutants in
# MUTATION_JOBS processes (default: one per core); with MUTATION_RETRY=1 only the mutants the
# group's last report lists as survivors run again (the module unchanged since).
# For a mutmut group, MUTATION_RETRY=1 reruns what the group's last run (its newest scratch
# copy) did not kill, or did not reach, against the current tests (tools/mutmut_retry.py).
# The learner's step is C (export/c/emran_net.c, the extension the Python learner runs), out of
# both tools' reach: c-learner goes to tools/mutate_c.py, which rebuilds the extension in a
# scratch copy per mutant (seconds each) and so tries a seeded sample of its mutants,
# MUTATION_SAMPLE of them (default 120) with seed MUTATION_SEED (default 1), in MUTATION_JOBS
# copies (default 1), starting none after MUTATION_TIME_LIMIT seconds (0, the default: none).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
declare -A MUTATE=(
  [smc]='"src/emran/control/smc.py", "src/emran/control/law.py"'
  [metrics]='"src/emran/metrics.py"'
  [control]='"src/emran/control/pid.py", "src/emran/control/computed_torque.py", "src/emran/control/boundary_layer.py", "src/emran/control/estimators.py", "src/emran/control/_fallback.py"'
  [trajectory]='"src/emran/trajectory/*"'
  [dynamics]='"src/emran/robots/dynamics.py"'
  [network]='"src/emran/network/rbf.py", "src/emran/network/growth.py", "src/emran/network/pruning.py", "src/emran/network/kalman.py"'
  [learner]='"src/emran/network/emran.py", "src/emran/network/config.py", "src/emran/network/backends.py"'
  [parts]='"src/emran/network/parts/*"'
)
# kernel groups: the module, then the tests (fast ones first: a mutant stops at its first failure)
declare -A KERNELS=(
  [kernels-fast]='src/emran/control/_fast.py tests/control/test_control_pid.py tests/control/test_control_step_faults_and_saturation.py tests/study/test_fast_paths.py tests/control/test_control_smc.py'
  [kernels-filter]='src/emran/trajectory/_filter.py tests/trajectory/test_trajectory_filter_law.py tests/trajectory/test_trajectory.py tests/trajectory/test_trajectory_short_sequences_and_arguments.py tests/trajectory/test_trajectory_joint_space.py tests/trajectory/test_trajectory_training.py --deselect tests/trajectory/test_trajectory.py::test_compiled_law_equals_interpreted_law'
)
# the C library: the file, then the tests (fast ones first; tests/export runs emran_net_init,
# emran_net_init_scratch's checks and emran_net_load, which the Python learner does not call)
declare -A C_FILES=(
  [c-learner]='src/emran/export/c/emran_net.c tests/network/test_network_backends.py tests/network/test_network_c_step_equals_numpy.py tests/network/test_network_step_thresholds_and_overflows.py tests/network/test_network_innovation_gate.py tests/network/test_growth_rms_criterion.py tests/network/test_network_refused_steps.py tests/network/test_network_emran.py::test_c_and_numpy_backends_agree_step_by_step tests/network/test_network_robustness.py tests/network/test_network_many_outputs.py tests/export/test_export_c_entry_points.py tests/export/test_export_equivalence.py'
  [c-law]='src/emran/export/c/emran_smc.c tests/control/test_control_law.py tests/control/test_control_law_solve_and_refusals.py tests/export/test_export_controller_sector_and_init.py tests/control/test_control_smc.py tests/control/test_control_faults.py tests/study/test_study_compiled.py tests/export/test_export_guard.py tests/export/test_export_equivalence.py'
)
declare -A TESTS=(
  [smc]='"tests/control/test_control_law.py", "tests/control/test_control_law_solve_and_refusals.py", "tests/control/test_control_smc.py", "tests/control/test_control_smc_arguments.py", "tests/control/test_control_faults.py", "tests/study/test_fast_paths.py"'
  [metrics]='"tests/test_metrics.py", "tests/test_metrics_small_inputs_and_arguments.py"'
  [control]='"tests/control/test_control_pid.py", "tests/control/test_control_disturbance_estimators.py", "tests/control/test_control_joint_count_and_terms.py", "tests/control/test_control_arguments.py", "tests/control/test_control_alternatives.py", "tests/control/test_control_estimators.py", "tests/control/test_control_faults.py", "tests/study/test_fast_paths.py"'
  [trajectory]='"tests/trajectory/test_trajectory.py", "tests/trajectory/test_trajectory_joint_space.py", "tests/trajectory/test_trajectory_training.py", "tests/trajectory/test_trajectory_short_sequences_and_arguments.py", "tests/test_sim_validation.py"'
  [dynamics]='"tests/robots/test_robots_dynamics.py"'
  [network]='"tests/network/test_network_rbf.py", "tests/network/test_network_growth.py", "tests/network/test_network_update.py", "tests/network/test_network_filter.py", "tests/network/test_network_churn.py", "tests/network/test_network_pruning.py", "tests/network/test_network_novelty_and_noise_equations.py", "tests/network/test_network_joint.py", "tests/network/test_network_step_thresholds_and_overflows.py"'
  [parts]='"tests/network/test_network_parts.py", "tests/network/test_network_config.py", "tests/network/test_network_backends.py", "tests/network/test_network_update.py", "tests/network/test_network_pruning.py", "tests/network/test_network_growth.py", "tests/network/test_network_joint.py", "tests/network/test_network_tail_blocks.py", "tests/network/test_network_save_load.py", "tests/network/test_network_forget.py", "tests/network/test_network_emran.py", "tests/network/test_network_churn.py"'
  [learner]='"tests/network/test_network_backends.py", "tests/network/test_network_config.py", "tests/network/test_network_parts.py", "tests/network/test_network_forget.py", "tests/network/test_network_joint.py", "tests/network/test_network_save_load.py", "tests/network/test_network_step_thresholds_and_overflows.py", "tests/network/test_network_c_step_equals_numpy.py", "tests/network/test_network_innovation_gate.py", "tests/network/test_growth_rms_criterion.py", "tests/network/test_network_robustness.py", "tests/network/test_network_emran.py", "--deselect", "tests/network/test_network_emran.py::test_long_winner_run_stays_positive_definite_and_converges", "--deselect", "tests/network/test_network_robustness.py::test_a_gated_learner_ignores_outliers_of_a_thousand_times_the_signal"'
)
groups=("$@")
[ ${#groups[@]} -eq 0 ] && groups=(smc metrics control trajectory dynamics network learner parts
                                   kernels-fast kernels-filter c-learner c-law)
mkdir -p "$root/docs/mutation"
for group in "${groups[@]}"; do
  if [ -n "${KERNELS[$group]:-}" ]; then
    read -r -a kernel_args <<<"${KERNELS[$group]}"  # no globbing of the test ids' brackets
    echo "== $group (tools/mutate_kernels.py)"
    retry=()  # MUTATION_RETRY=1: only the survivors of the last report, after new tests
    [ -n "${MUTATION_RETRY:-}" ] && retry=(--retry "docs/mutation/$group.txt")
    (cd "$root" && PYTHONPATH="$root/src" python3 tools/mutate_kernels.py \
      --jobs "${MUTATION_JOBS:-$(nproc)}" "${retry[@]}" --out "docs/mutation/$group.txt" \
      "${kernel_args[@]}")
    continue
  fi
  if [ -n "${C_FILES[$group]:-}" ]; then
    read -r -a c_args <<<"${C_FILES[$group]}"
    echo "== $group (tools/mutate_c.py)"
    limit=()
    [ "${MUTATION_TIME_LIMIT:-0}" != 0 ] && limit=(--time-limit "$MUTATION_TIME_LIMIT")
    (cd "$root" && python3 tools/mutate_c.py --file "${c_args[0]}" \
      --sample "${MUTATION_SAMPLE:-120}" --seed "${MUTATION_SEED:-1}" \
      --jobs "${MUTATION_JOBS:-1}" "${limit[@]}" --out "docs/mutation/$group.txt" \
      "${c_args[@]:1}")
    continue
  fi
  [ -n "${MUTATE[$group]:-}" ] || { echo "unknown group $group" >&2; exit 2; }
  if [ -n "${MUTATION_RETRY:-}" ]; then  # the last run's scratch copy: what it left alive, again
    work=$(ls -td "${TMPDIR:-/tmp}/emran-mutation-$group".* 2>/dev/null | head -1)
    [ -n "$work" ] || { echo "no earlier run of $group to retry" >&2; exit 2; }
    echo "== $group: retry in $work (tools/mutmut_retry.py)"
    python3 "$root/tools/mutmut_retry.py" "$work" "$group" "${MUTATION_JOBS:-2}" "${TESTS[$group]}"
    python3 "$root/tools/mutation_score.py" "$work/results.txt" "$group" "$root/docs/mutation/$group.txt"
    continue
  fi
  work=$(mktemp -d "${TMPDIR:-/tmp}/emran-mutation-$group.XXXXXX")
  cp -r "$root/src" "$root/tests" "$root/pyproject.toml" "$work/"
  cat >> "$work/pyproject.toml" <<TOML

[tool.mutmut]
source_paths = ["src"]
only_mutate = [${MUTATE[$group]}]
pytest_add_cli_args_test_selection = [${TESTS[$group]}]
pytest_add_cli_args = ["-p", "no:cacheprovider", "-x", "-q"]
disable_mutation_types = ["string"]
TOML
  echo "== $group in $work"
  # MUTATION_TIME_LIMIT (seconds, 0 = none): stop the run there; the mutants not reached are
  # "not checked" in the score file, which then scores the ones that ran
  (cd "$work" && env -u PYTHONPATH timeout "${MUTATION_TIME_LIMIT:-0}" \
     mutmut run --max-children "${MUTATION_JOBS:-2}" >"$work/run.log" 2>&1 || true)
  (cd "$work" && env -u PYTHONPATH mutmut results --all true >"$work/results.txt" 2>&1 || true)
  python3 "$root/tools/mutation_score.py" "$work/results.txt" "$group" "$root/docs/mutation/$group.txt"
done
