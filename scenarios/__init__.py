"""The bundled scenarios, drive cycles and engine data of cvt-fmu (package data, installed as
``vehicle.scenarios``): edit or copy the TOML files here; every data file has its source note in its folder."""
