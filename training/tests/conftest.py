import pytest
import torch

torch.set_num_threads(1)


@pytest.fixture(scope="session")
def tiny_dataset(tmp_path_factory):
    from scenewalk_training import synthetic

    return synthetic.write(tmp_path_factory.mktemp("dataset"))
