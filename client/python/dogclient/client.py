"""DogClient: a channel to dogserve and typed calls returning InferenceArrays."""

from typing import Optional, Sequence, Tuple

import grpc

from dog.v1 import inference_pb2, inference_pb2_grpc

from .results import InferenceArrays, response_to_arrays


class DogClient:
    """Insecure (or given-credentials) channel to `address`; use as a context manager."""

    def __init__(self, address: str, credentials: Optional[grpc.ChannelCredentials] = None,
                 token: str = "", timeout_s: float = 10.0):
        self._channel = (grpc.secure_channel(address, credentials) if credentials
                         else grpc.insecure_channel(address))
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

    def list_models(self):
        return self._call(self.stub.ListModels, inference_pb2.ListModelsRequest()).models
