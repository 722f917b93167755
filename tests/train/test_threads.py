from sinrl.train.threads import batch_threads


def test_batch_threads_follow_omp_num_threads(monkeypatch):
    monkeypatch.delenv("OMP_NUM_THREADS", raising=False)
    assert batch_threads() == 2
    monkeypatch.setenv("OMP_NUM_THREADS", "1")
    assert batch_threads() == 1
    monkeypatch.setenv("OMP_NUM_THREADS", "lots")
    assert batch_threads(3) == 3
