#!/usr/bin/env bash
# A twin Monte-Carlo study as a Slurm job array: array task I of N runs shard I/N (the
# runs i with i mod N = I) into its own folder; when all tasks are done, merge them:
#
#   jid=$(sbatch --parsable jobs/slurm/mc.sbatch)
#   sbatch --dependency=afterok:$jid --wrap "twin mc merge out/mc-study/shard-* --out out/mc-study/merged"
#
# Rows do not depend on the shard count or the thread count, so the merged table is the
# one an unsharded study would write (wall_s aside). A task that is preempted or requeued
# resumes its shard (--resume) without redoing finished runs. Run from the repository
# root with `twin` on PATH, or set TWIN (e.g. TWIN=target/release/twin after
# `cargo build --release --locked --bin twin`).
#SBATCH --job-name=twin-mc
#SBATCH --array=0-7
#SBATCH --cpus-per-task=2
#SBATCH --mem=2G
#SBATCH --time=02:00:00
#SBATCH --requeue
#SBATCH --output=mc-%A_%a.log
set -euo pipefail
TWIN=${TWIN:-twin}
SCENE=${SCENE:-scenes/suitcase.toml}
STUDY=${STUDY:-out/mc-study}
export RAYON_NUM_THREADS=${SLURM_CPUS_PER_TASK:-2}
"$TWIN" mc "$SCENE" \
  --runs 100 --seed 1 \
  --vary sensors.imu.accel_noise_density_mps2_rthz=0.001..0.04 \
  --vary twin.trigger_jitter_s=0,1e-4 \
  --shard "$SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT" \
  --out "$STUDY/shard-$SLURM_ARRAY_TASK_ID" \
  --resume --quiet
