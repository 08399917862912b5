"""Stage `control_case1`: paper case 1 (fixed target p_ref = [0.5, 0, 0.5] m, Table 5, Figs. 9-14).

See pipelines/control.py for what it reads and writes; conf/control_case1.yaml for the defaults.
"""
import hydra
from omegaconf import DictConfig

from pipelines._app import preflight, stage_main
from pipelines.control import run


@hydra.main(version_base=None, config_path="../conf", config_name="control_case1")
def main(cfg: DictConfig) -> None:
    stage_main(run, cfg)


if __name__ == "__main__":
    preflight("control_case1")
    main()
