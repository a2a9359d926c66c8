"""The README's parameter tables are the schemas' rendering; the shipped YAMLs fit them."""

from pathlib import Path

from tde_ros_utils.parameter_schema import load_schema, update_readme

README = Path(__file__).resolve().parents[1] / 'README.md'
SCHEMAS = {'controller': ('tde_fuzzy_controller.ros', 'controller_parameters.yaml'),
           'simulator': ('puma_sim_bridge', 'simulator_parameters.yaml'),
           'relay': ('tde_experiments.faults', 'relay_parameters.yaml')}


def _flat(tree: dict, prefix: str = '') -> dict:
    out = {}
    for key, value in tree.items():
        if isinstance(value, dict):
            out.update(_flat(value, f'{prefix}{key}.'))
        else:
            out[prefix + key] = value
    return out


def test_readme_tables_are_generated_from_the_schemas():
    text = README.read_text()
    for package, resource in SCHEMAS.values():
        assert f'<!-- parameters: {package}:{resource} begin -->' in text, resource
    assert update_readme(text) == text, \
        'README parameter tables differ from the schemas: run make parameter-docs'


def test_installed_config_yamls_name_schema_parameters_with_accepted_values(
        controller_params, simulator_params):
    for params, which in ((controller_params, 'controller'), (simulator_params, 'simulator')):
        schema = load_schema(*SCHEMAS[which])
        values = _flat(params)
        unknown = [name for name in values if name not in schema]
        assert not unknown, (which, unknown)
        schema.validate(values)
