"""A small ensemble on a local Dask cluster: synthetic soft- and firm-soil motions, two controllers.

Writes a study config, runs it with ``run_study`` on a two-worker LocalCluster (as ``mrptmd study`` does), and
draws the summary; run it again and it only reports, since every task is done.

    python examples/small_ensemble.py [--out DIR] [--small]
"""

import matplotlib

matplotlib.use("Agg")
from _common import arguments

from mrptmd.reports.study_report import build_study_report
from mrptmd.validation.ensemble.config import load_study
from mrptmd.validation.ensemble.runner import run_study

CONFIG = """
[study]
scales = {scales}
controllers = ["passive_off", "passive_on", "stft"]
chunk_size = 10

[[families]]
site = "soft"
count = {count}
seed = 1

[[families]]
site = "firm"
count = {count}
seed = 100
"""


def main():
    args = arguments(__doc__.splitlines()[0])
    path = args.out / "small_ensemble.toml"
    path.write_text(CONFIG.format(scales="[1.0]" if args.small else "[0.5, 1.0, 2.0]", count=1 if args.small else 4))
    config = load_study(path)
    result = run_study(config, args.out / "small_ensemble", workers=2)
    print(f"{result.tasks_run} tasks run, {result.tasks_skipped} already done, {result.tasks_per_second:.1f} tasks/s")
    html, _ = build_study_report(args.out / "small_ensemble", config.drift_threshold)
    print(f"figure: {html.parent / 'figures' / 'reductions.png'}")


if __name__ == "__main__":
    main()
