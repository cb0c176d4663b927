"""The package installs the way `colcon build` and `ros2 run` expect.

One colcon build into a temporary folder is shared by all tests here; the
checks then read the install tree through ament_index_python, as `ros2 run`
would.
"""

import ast
import glob
import os
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
PACKAGE = 'sepso_planner'
SHARE_DIRS = ('config', 'launch')
ROOT_LEFTOVERS = ('build', 'install', 'log')
ROS_MESSAGE_DEPENDS = {
    'rclpy', 'std_msgs', 'geometry_msgs', 'nav_msgs', 'visualization_msgs',
    'diagnostic_msgs',
}


def _setup_tree():
    return ast.parse((REPO / 'setup.py').read_text(encoding='utf-8'))


def _module_constants(tree):
    """Map top-level ``NAME = <literal>`` assignments to their values."""
    constants = {}
    for node in tree.body:
        if isinstance(node, ast.Assign) and len(node.targets) == 1:
            target = node.targets[0]
            if isinstance(target, ast.Name):
                try:
                    constants[target.id] = ast.literal_eval(node.value)
                except ValueError:
                    pass
    return constants


def console_scripts():
    """Names of the console scripts setup.py declares.

    Finds the ``'console_scripts'`` key of the entry_points dict, whether its
    value is written inline or as a module-level name.
    """
    tree = _setup_tree()
    constants = _module_constants(tree)
    entries = None
    for node in ast.walk(tree):
        if not isinstance(node, ast.Dict):
            continue
        for key, value in zip(node.keys, node.values):
            if isinstance(key, ast.Constant) and key.value == 'console_scripts':
                if isinstance(value, ast.Name):
                    entries = constants[value.id]
                else:
                    entries = ast.literal_eval(value)
    assert entries is not None, "no 'console_scripts' entry in setup.py"
    names = [entry.split('=', 1)[0].strip() for entry in entries]
    assert names and all(names), f'malformed console_scripts: {entries!r}'
    return names


def _build_log(log_base):
    logs = sorted(Path(log_base).glob(f'**/{PACKAGE}/stdout_stderr.log'))
    return '\n'.join(p.read_text(encoding='utf-8', errors='replace')
                     for p in logs)


@pytest.fixture(scope='module')
def colcon_install(tmp_path_factory):
    """Run one `colcon build` of this package; yield the install prefix."""
    tmp = tmp_path_factory.mktemp('colcon')
    leftovers_before = {d for d in ROOT_LEFTOVERS if (REPO / d).exists()}
    egg_info_before = set(REPO.glob('*.egg-info'))
    colcon = Path(sys.executable).parent / 'colcon'
    env = dict(os.environ)
    # Keep a developer's ~/.colcon/defaults.yaml out of the build.
    env['COLCON_HOME'] = str(tmp / 'colcon_home')
    # --paths names the package folder itself, so colcon crawls nothing
    # (.venv, caches); --log-base is a global option and goes before `build`.
    cmd = [
        str(colcon), '--log-base', str(tmp / 'log'),
        'build',
        '--paths', str(REPO),
        '--packages-select', PACKAGE,
        '--build-base', str(tmp / 'build'),
        '--install-base', str(tmp / 'install'),
        '--event-handlers', 'desktop_notification-', 'terminal_title-',
    ]
    result = subprocess.run(
        cmd, cwd=tmp, env=env, capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, (
        f'colcon build failed ({result.returncode}):\n{result.stdout}\n'
        f'{result.stderr}\n--- package log ---\n{_build_log(tmp / "log")}')
    # Isolated install (colcon's default): one prefix per package.
    prefix = tmp / 'install' / PACKAGE
    assert prefix.is_dir(), f'no {prefix}:\n{result.stdout}'
    yield {
        'prefix': prefix,
        'leftovers_before': leftovers_before,
        'egg_info_before': egg_info_before,
    }


@pytest.fixture
def ament_env(colcon_install, monkeypatch):
    monkeypatch.setenv('AMENT_PREFIX_PATH', str(colcon_install['prefix']))
    return colcon_install['prefix']


def test_build_leaves_source_tree_clean(colcon_install):
    new = {d for d in ROOT_LEFTOVERS if (REPO / d).exists()}
    assert new <= colcon_install['leftovers_before'], (
        f'colcon left {sorted(new)} in {REPO}')
    assert set(REPO.glob('*.egg-info')) <= colcon_install['egg_info_before']


def test_package_is_registered_in_ament_index(ament_env):
    from ament_index_python.packages import (
        get_package_prefix, get_package_share_directory, get_packages_with_prefixes)

    assert PACKAGE in get_packages_with_prefixes()
    assert Path(get_package_prefix(PACKAGE)) == ament_env
    share = Path(get_package_share_directory(PACKAGE))
    assert share == ament_env / 'share' / PACKAGE
    assert (share / 'package.xml').is_file()


def test_console_scripts_are_where_ros2_run_looks(ament_env):
    from ament_index_python.packages import get_package_prefix

    lib_dir = Path(get_package_prefix(PACKAGE)) / 'lib' / PACKAGE
    for name in console_scripts():
        exe = lib_dir / name
        assert exe.is_file(), f'{name} not installed in {lib_dir}'
        assert os.access(exe, os.X_OK), f'{exe} is not executable'


def test_shipped_config_and_launch_files_are_installed(ament_env):
    from ament_index_python.packages import get_package_share_directory

    share = Path(get_package_share_directory(PACKAGE))
    for top in SHARE_DIRS:
        for source in sorted((REPO / top).rglob('*')):
            rel = source.relative_to(REPO)
            if source.is_file() and not any(
                    part.startswith('.') or part == '__pycache__'
                    for part in rel.parts):
                assert (share / rel).is_file(), f'{rel} not installed'
    assert (share / 'config' / 'hyperparams' / 'paper_dtpso.yaml').is_file()


def test_package_xml_declares_runtime_depends():
    root = ET.parse(REPO / 'package.xml').getroot()
    assert root.get('format') == '3'
    assert root.findtext('name') == PACKAGE
    assert root.findtext('export/build_type') == 'ament_python'
    exec_depends = {e.text.strip() for e in root.iter('exec_depend')}
    missing = (ROS_MESSAGE_DEPENDS | {'python3-torch'}) - exec_depends
    assert not missing, f'package.xml lacks exec_depend on {sorted(missing)}'


# Import name -> rosdep key, where the two differ (message packages and rclpy share their names).
ROSDEP_KEYS = {
    'numpy': 'python3-numpy', 'yaml': 'python3-yaml', 'torch': 'python3-torch',
    'matplotlib': 'python3-matplotlib', 'tqdm': 'python3-tqdm', 'shapely': 'python3-shapely',
    'scipy': 'python3-scipy', 'PIL': 'python3-pil',
}
INSTALLED = ('sepso_planner', 'sepso_sim', 'sepso_msgs_json')
# Runtime imports with no rosdep key: package.xml names them in a comment, requirements.txt pins them.
PIP_ONLY = {'mcap', 'ray'}  # ray: the evolver's --backend ray only


def _runtime_imports():
    """Top-level names of every non-stdlib, non-project module the installed packages import."""
    tops = set()
    for package in INSTALLED:
        for path in (REPO / package).rglob('*.py'):
            for node in ast.walk(ast.parse(path.read_text(encoding='utf-8'))):
                if isinstance(node, ast.Import):
                    tops.update(a.name.split('.')[0] for a in node.names)
                elif isinstance(node, ast.ImportFrom) and node.level == 0:
                    tops.add(node.module.split('.')[0])
    return tops - set(sys.stdlib_module_names) - set(INSTALLED)


def test_package_xml_declares_every_runtime_import():
    """What the installed package imports is an exec_depend; test-only libraries are not imported by it."""
    root = ET.parse(REPO / 'package.xml').getroot()
    exec_depends = {e.text.strip() for e in root.iter('exec_depend')}
    test_depends = {e.text.strip() for e in root.iter('test_depend')}
    imports = _runtime_imports()
    text = (REPO / 'package.xml').read_text(encoding='utf-8')
    pins = (REPO / 'requirements.txt').read_text(encoding='utf-8')
    for name in imports & PIP_ONLY:
        assert f'pip install {name}' in text and f'\n{name}==' in pins, name
    needed = {ROSDEP_KEYS.get(name, name) for name in imports - PIP_ONLY}
    assert needed - exec_depends == set(), f'imported at run time but not exec_depend: {sorted(needed - exec_depends)}'
    assert needed & test_depends == set(), f'imported at run time but only test_depend: {sorted(needed & test_depends)}'
    assert 'ompl' not in imports


def test_package_xml_and_setup_py_agree_on_version():
    root = ET.parse(REPO / 'package.xml').getroot()
    versions = [
        kw.value.value for node in ast.walk(_setup_tree())
        if isinstance(node, ast.Call)
        for kw in node.keywords
        if kw.arg == 'version' and isinstance(kw.value, ast.Constant)]
    assert versions == [root.findtext('version')]


@pytest.mark.skipif(not (REPO / PACKAGE / '__init__.py').is_file(),
                    reason=f'{PACKAGE}/__init__.py not written yet')
def test_native_kernel_source_is_installed_beside_its_loader(colcon_install):
    """native_contact.py compiles native/contact_count.c on the machine that runs it: both must be installed."""
    prefix = colcon_install['prefix']
    loaders = list(prefix.glob(f'**/{PACKAGE}/engine/native_contact.py'))
    assert len(loaders) == 1, loaders
    assert (loaders[0].parent / 'native' / 'contact_count.c').is_file()


def test_installed_package_imports_from_install_prefix(colcon_install, tmp_path):
    prefix = colcon_install['prefix']
    site_dirs = [
        d for pattern in ('lib/python*/site-packages',
                          'local/lib/python*/dist-packages',
                          'lib/python*/dist-packages')
        for d in sorted(glob.glob(str(prefix / pattern)))
        if (Path(d) / PACKAGE / '__init__.py').is_file()]
    assert len(site_dirs) == 1, f'{PACKAGE} installed in {site_dirs}'
    code = (
        'import sys; sys.path.insert(0, sys.argv[1]); '
        f'import {PACKAGE}; print({PACKAGE}.__file__)')
    env = {k: v for k, v in os.environ.items() if k != 'PYTHONPATH'}
    # cwd outside the repo, so the working tree cannot shadow the install.
    result = subprocess.run(
        [sys.executable, '-c', code, site_dirs[0]],
        cwd=tmp_path, env=env, capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    imported = Path(result.stdout.strip().splitlines()[-1]).resolve()
    assert imported.is_relative_to(prefix.resolve()), imported
