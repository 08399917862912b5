# Plug-in controllers and models (ffsr/plugins.py): name -> {_target_: module.factory, <its settings>}.
# None by default; `hydra.searchpath=[file://examples/conf] plugins=examples` brings in the examples'.
{}
