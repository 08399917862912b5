"""Stage `control_case1`: paper case 1 (fixed target p_ref = [0.5, 0, 0.5] m, Table 5, Figs. 9-14).

See pipelines/control.py for what it reads and writes; conf/control_case1.yaml for the defaults.
"""
from pipelines._app import entry, launch
from pipelines.control import run

main = entry(run, "control_case1")


if __name__ == "__main__":
    launch(main, "control_case1")
