"""DogClient: a channel to dogserve and typed calls returning InferenceArrays."""

import json
from typing import Optional, Sequence, Tuple

import grpc

from dog.v1 import inference_pb2, inference_pb2_grpc

from .results import InferenceArrays, response_to_arrays


def channel_options(lb_policy: str) -> list:
    """gRPC channel options balancing over every address `lb_policy` ("" = gRPC's pick_first)
    and watching each server's health (grpc.health.v1, service ""), so that a server going
    NOT_SERVING on SIGTERM gets no new calls during its shutdown grace."""
    if not lb_policy:
        return []
    config = {"loadBalancingConfig": [{lb_policy: {}}], "healthCheckConfig": {"serviceName": ""}}
    return [("grpc.lb_policy_name", lb_policy), ("grpc.service_config", json.dumps(config))]


class DogClient:
    """Insecure (or given-credentials) channel to `address`; use as a context manager.

    `address` may list several servers ("ipv4:127.0.0.1:50061,127.0.0.1:50062", or a DNS name
    with several records): calls rotate over the healthy ones with `lb_policy` (round_robin, as
    the C++ client and dogctl)."""

    def __init__(self, address: str, credentials: Optional[grpc.ChannelCredentials] = None,
                 token: str = "", timeout_s: float = 10.0, lb_policy: str = "round_robin"):
        options = channel_options(lb_policy)
        self._channel = (grpc.secure_channel(address, credentials, options=options) if credentials
                         else grpc.insecure_channel(address, options=options))
        self.stub = inference_pb2_grpc.DogInferenceStub(self._channel)
        self.timeout_s = timeout_s
        self._metadata: Sequence[Tuple[str, str]] = (
            (("authorization", f"Bearer {token}"),) if token else ())

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False

    def close(self):
        self._channel.close()

    def wait_ready(self, timeout_s: float = 10.0):
        grpc.channel_ready_future(self._channel).result(timeout=timeout_s)

    def _call(self, method, request):
        return method(request, timeout=self.timeout_s, metadata=self._metadata)

    def baseline(self, grid, **request_fields) -> InferenceArrays:
        return response_to_arrays(self.baseline_raw(grid, **request_fields))

    def segment(self, grid, model_name: str = "", **request_fields) -> InferenceArrays:
        return response_to_arrays(self._call(self.stub.Segment, inference_pb2.InferenceRequest(
            grid=grid, model_name=model_name, **request_fields)))

    def orient(self, grid, model_name: str = "", **request_fields) -> InferenceArrays:
        return response_to_arrays(self._call(self.stub.Orient, inference_pb2.InferenceRequest(
            grid=grid, model_name=model_name, **request_fields)))

    def baseline_raw(self, grid, **request_fields) -> inference_pb2.InferenceResponse:
        return self._call(self.stub.Baseline,
                          inference_pb2.InferenceRequest(grid=grid, **request_fields))

    def register_shared_memory(self, name: str, path: str, byte_size: int):
        """Registers the sealed memfd at `path` under `name` (SharedMemoryRegion does this)."""
        self._call(self.stub.RegisterSharedMemory, inference_pb2.RegisterSharedMemoryRequest(
            name=name, path=path, byte_size=byte_size))

    def unregister_shared_memory(self, name: str):
        self._call(self.stub.UnregisterSharedMemory,
                   inference_pb2.UnregisterSharedMemoryRequest(name=name))

    def list_models(self):
        return self._call(self.stub.ListModels, inference_pb2.ListModelsRequest()).models
