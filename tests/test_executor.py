"""The one executor: results in order, failures recorded, the same results on every kind."""

import pytest

from cvt_fmu.executor import Executor


def square(x):
    if x == 3:
        raise ValueError("three is refused")
    return x * x


@pytest.mark.parametrize("workers", (1, 2))
def test_map_keeps_the_order_and_raises_the_first_error(workers):
    ex = Executor(workers=workers)
    assert ex.map(square, [5, 1, 2]) == [25, 1, 4]
    with pytest.raises(ValueError, match="three"):
        ex.map(square, [1, 3, 2])


def test_as_completed_records_a_failure_and_goes_on():
    outcomes = sorted(Executor(workers=2).as_completed(square, [1, 3, 4]), key=lambda o: o.index)
    assert [o.ok for o in outcomes] == [True, False, True]
    assert outcomes[2].result == 16 and "three is refused" in outcomes[1].error


def test_bad_settings_are_refused():
    with pytest.raises(ValueError, match="executor = 'slurm'"):
        Executor("slurm")
    with pytest.raises(ValueError, match=r"workers = 0 is outside"):
        Executor(workers=0)
    with pytest.raises(ValueError, match="needs the dask executor"):
        Executor("local", scheduler="tcp://host:8786")


@pytest.mark.slow
def test_a_dask_local_cluster_gives_the_same_results():
    pytest.importorskip("dask.distributed")
    outcomes = sorted(Executor("dask", workers=2).as_completed(square, [2, 3, 5]), key=lambda o: o.index)
    assert [o.result for o in outcomes] == [4, None, 25] and not outcomes[1].ok
