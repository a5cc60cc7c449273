# Sourced by paper_budget.sh and surrogate_budget.sh (not run on its own).
# export_trials EXPERIMENT_DIR: write the summaries of its finished trials to
# $SUMMARY/<basename of EXPERIMENT_DIR> and, when COMMIT=1, commit them in $SUMMARY_REPO.
# Needs: ROOT, SAQD, SUMMARY, SUMMARY_REPO, COMMIT, BUDGET_NAME (e.g. "paper budget").
export_trials() {
  local src="$1" dst="$SUMMARY/$(basename "$1")" written tag
  tag="${BUDGET_NAME// /_}"
  written=$(PYTHONPATH="${PYTHONPATH:-$ROOT}" "$(dirname "$SAQD")/python" "$ROOT/scripts/export_summaries.py" "$src" "$dst")
  [ -n "$written" ] || return 0
  echo "$written" | sed "s/^/[$tag] exported /"
  if [ "$COMMIT" = 1 ]; then
    for _ in 1 2 3 4 5; do
      git -C "$SUMMARY_REPO" add "$dst" && \
        git -C "$SUMMARY_REPO" commit -q -m "$BUDGET_NAME: $(echo "$written" | wc -l) finished trial(s) of $(basename "$1") (summaries)" -- "$dst" && break
      sleep 2  # another git process holds the index lock
    done
  fi
}
