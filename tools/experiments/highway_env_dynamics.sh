#!/usr/bin/env bash
# Reruns every figure of docs/EXPERIMENTS.md "highway-env dynamics": the policies and the rule
# driver on configs/highway_env.toml, the one-key variants, the quirks turned off one at a
# time, and the failure anatomy with the ceiling. Deterministic: the rates do not depend on
# the machine's load (only the wall time does).
#
#   bash tools/experiments/highway_env_dynamics.sh OUT_DIR     (about 15 minutes on 2 cores)
#
# CPPO=path/to/cppo overrides ./target/release/cppo; PYTHON the interpreter with cppo installed.
set -euo pipefail
cd "$(dirname "$0")/../.."
out=${1:?usage: highway_env_dynamics.sh OUT_DIR}
cppo=${CPPO:-./target/release/cppo}
py=${PYTHON:-python3}
mkdir -p "$out/configs"
he=configs/highway_env.toml
eval_rates() {  # eval_rates LABEL POLICY CONFIG: success / time-out rates at N_sv 0, 2, 4, 6
  "$cppo" eval --policy "$2" --config "$3" --vehicles 0,2,4,6 --episodes 200 --seed 0 --json \
    > "$out/eval_$1.json"
  "$py" - "$1" "$out/eval_$1.json" <<'PY'
import json, sys
rows = json.load(open(sys.argv[2]))["rows"]
succ = " / ".join(f"{r['success']:.1f}" for r in rows)
print(f"| {sys.argv[1]} | {succ} | {rows[-1]['timeout']:.1f} |")
PY
}

# The policies.
[ -d "$out/he0/pi3" ] || "$cppo" train --config configs/cppo_highway_env.toml --seed 0 --out "$out/he0"
for s in 1 2; do
  [ -d "$out/he$s/pi3" ] || "$cppo" train --config configs/cppo_highway_env.toml --seed $s --out "$out/he$s"
done
sed 's/^episodes = 95000 .*/episodes = 195000/' configs/cppo_highway_env.toml \
  | sed "s|^task_file = \"highway_env.toml\"|task_file = \"$PWD/configs/highway_env.toml\"|" \
  > "$out/configs/cppo_highway_env_200k.toml"
[ -d "$out/he200k/pi3" ] || "$cppo" train --config "$out/configs/cppo_highway_env_200k.toml" --seed 0 --out "$out/he200k"
[ -d "$out/cppo0/pi3" ] || "$cppo" train --method cppo --seed 0 --out "$out/cppo0"
sed 's/^kind = "cppo" .*/kind = "highway_env"/' configs/cppo_highway_env.toml \
  | sed "s|^task_file = \"highway_env.toml\"|task_file = \"$PWD/configs/highway_env.toml\"|" \
  > "$out/configs/cppo_highway_env_reward.toml"
[ -d "$out/hereward/pi3" ] || "$cppo" train --config "$out/configs/cppo_highway_env_reward.toml" --seed 0 --out "$out/hereward"

echo "## policies on highway-env's dynamics (success % at N_sv 0/2/4/6 | time-out % at 6)"
eval_rates "cppo-default-task" "$out/cppo0/pi3" "$he"
for s in 0 1 2; do eval_rates "cppo_highway_env-seed$s" "$out/he$s/pi3" "$he"; done
eval_rates "cppo_highway_env-200k" "$out/he200k/pi3" "$he"
eval_rates "cppo_highway_env-he-reward" "$out/hereward/pi3" "$he"
eval_rates "rule" rule "$he"

echo "## one-key variants of highway_env.toml (rule, then the 200k policy)"
variant() {  # variant NAME SED-EXPRESSION
  sed "$2" "$he" > "$out/configs/he_$1.toml"
  eval_rates "rule-$1" rule "$out/configs/he_$1.toml"
  eval_rates "best-$1" "$out/he200k/pi3" "$out/configs/he_$1.toml"
}
variant quirks_none 's/^quirks = "highway_env_1_12" .*/quirks = "none"/'
variant tow3 's/^tow_crashed_after_s = inf .*/tow_crashed_after_s = 3.0/'
variant accel8 's/^max_accel_mps2 = inf .*/max_accel_mps2 = 8.0/'
variant reward_cppo 's/^kind = "highway_env"/kind = "cppo"/'
eval_rates "rule-default-task" rule configs/task.toml
eval_rates "best-default-task" "$out/he200k/pi3" configs/task.toml

echo "## quirks off one at a time"
for q in route_prediction_jump yield_release_to_speed_limit idm_desired_gap_unfloored; do
  "$py" - "$q" "$he" "$out/configs/he_no_$q.toml" <<'PY'
import re, sys
quirk, src, dst = sys.argv[1:]
names = re.findall(r"^    pub (\w+): bool,", open("crates/cppo-sim/src/quirks.rs").read(), re.M)
assert quirk in names, (quirk, names)
table = "\n".join(f"{n} = {'false' if n == quirk else 'true'}" for n in names)
text = open(src).read().replace('quirks = "highway_env_1_12"', "")
text = text.replace("[simulation]", "[simulation.quirks]\n" + table, 1)
open(dst, "w").write(text)
PY
  eval_rates "rule-no-$q" rule "$out/configs/he_no_$q.toml"
  eval_rates "best-no-$q" "$out/he200k/pi3" "$out/configs/he_no_$q.toml"
done

echo "## failure anatomy and ceiling (rule driver and the 200k policy)"
"$cppo" eval --policy rule --config "$he" --vehicles 0 --episodes 200 --seed 0 --export "$out/exp/rule_0" > /dev/null
for n in 4 6; do
  "$cppo" eval --policy rule --config "$he" --vehicles $n --episodes 200 --seed 0 --export "$out/exp/rule_$n" > /dev/null
  "$cppo" eval --policy "$out/he200k/pi3" --config "$he" --vehicles $n --episodes 200 --seed 0 --export "$out/exp/best_$n" > /dev/null
done
"$py" crates/cppo-py/examples/failure_anatomy.py --reference "$out/exp/rule_0" \
  "$out/exp/rule_4" "$out/exp/best_4" "$out/exp/rule_6" "$out/exp/best_6"
