import pytest

from sinrl.train import threads


def test_the_budget_comes_from_the_option_the_environment_or_the_default(monkeypatch):
    monkeypatch.delenv("SINRL_THREADS", raising=False)
    monkeypatch.delenv("OMP_NUM_THREADS", raising=False)
    monkeypatch.setattr(threads, "available_cpus", lambda: 4)
    assert threads.thread_budget() == threads.DEFAULT_THREADS == 1
    monkeypatch.setenv("OMP_NUM_THREADS", "2")
    assert threads.thread_budget() == 2
    monkeypatch.setenv("SINRL_THREADS", "3")
    assert threads.thread_budget() == 3 and threads.thread_budget(2) == 2


def test_the_budget_never_exceeds_the_cpus_the_process_may_use(monkeypatch):
    monkeypatch.setattr(threads, "available_cpus", lambda: 2)
    monkeypatch.setenv("SINRL_THREADS", "8")
    assert threads.thread_budget() == 2 and threads.thread_budget(16) == 2
    monkeypatch.setenv("SINRL_THREADS", "lots")
    with pytest.raises(ValueError, match="SINRL_THREADS must be a positive integer"):
        threads.thread_budget()
    with pytest.raises(ValueError, match="threads must be a positive integer"):
        threads.thread_budget(0)


def test_the_cgroup_quota_caps_the_affinity(monkeypatch, tmp_path):
    quota = tmp_path / "cpu.max"
    monkeypatch.setattr(threads, "CGROUP_V2", quota)
    quota.write_text("max 100000\n")
    assert threads.cgroup_cpus() is None
    quota.write_text("150000 100000\n")
    assert threads.cgroup_cpus() == 1.5 and threads.available_cpus() == 1


@pytest.mark.parametrize("given, expected", [(None, "PASSIVE"), ("ACTIVE", "ACTIVE")])
def test_waiting_openmp_threads_sleep_unless_the_user_says_otherwise(given, expected):
    import os
    import subprocess
    import sys

    env = {k: v for k, v in os.environ.items() if k != "OMP_WAIT_POLICY"}
    if given:
        env["OMP_WAIT_POLICY"] = given
    out = subprocess.run([sys.executable, "-c", "import os, sinrl; "
                          "print(os.environ['OMP_WAIT_POLICY'])"], env=env, check=True,
                         capture_output=True, text=True).stdout.strip()
    assert out == expected


MALLOC_PROBE = """
import ctypes, resource, sinrl, torch
torch.set_num_threads(1)
for _ in range(3):  # warm: the allocator's first growth
    [torch.empty(300_000).fill_(1.0) for _ in range(8)]
before = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
for _ in range(50):
    [torch.empty(300_000).fill_(1.0) for _ in range(8)]  # ~1.2 MB buffers, freed each round
print(resource.getrusage(resource.RUSAGE_SELF).ru_minflt - before)
"""


@pytest.mark.skipif(not __import__("sys").platform.startswith("linux"), reason="glibc only")
@pytest.mark.parametrize("user_setting", [False, True])
def test_the_allocator_keeps_freed_memory_unless_the_user_tunes_it(user_setting):
    import os
    import subprocess
    import sys

    from sinrl._runtime import user_sets_malloc

    env = {k: v for k, v in os.environ.items() if not k.startswith("MALLOC_")}
    env.pop("GLIBC_TUNABLES", None)
    if user_setting:
        env["MALLOC_TOP_PAD_"] = "0"
    assert user_sets_malloc(env) == user_setting
    assert user_sets_malloc({"GLIBC_TUNABLES": "glibc.malloc.trim_threshold=1"})
    faults = int(subprocess.run([sys.executable, "-c", MALLOC_PROBE], env=env, check=True,
                                capture_output=True, text=True).stdout.strip())
    # kept memory: reused pages, no fresh faults; glibc's adaptive default with this setting
    # of the user's maps and unmaps the buffers (hundreds of faults a round)
    assert (faults > 1000) if user_setting else (faults < 200)
