#!/usr/bin/env python3
"""Container health check of dogserve through grpc.health.v1.Health/Check.

  dogserve-healthcheck [ADDRESS] [SERVICE]
    ADDRESS  gRPC address (default $DOG_HEALTH_ADDRESS or 127.0.0.1:50051)
    SERVICE  health service name (default $DOG_HEALTH_SERVICE or dog.v1.DogInference;
             "" asks for the server as a whole, a model name for that model)

Exit 0 when the answer is SERVING, 1 otherwise (NOT_SERVING, unknown service, no answer within
the timeout). Health is never token-checked, so no token is needed. When the server speaks TLS:
    DOG_HEALTH_TLS_CA           PEM root certificates (enables TLS)
    DOG_HEALTH_TLS_CERT/_KEY    client certificate and key (servers with tls-client-ca: mTLS)
    DOG_HEALTH_TLS_SERVER_NAME  name the server certificate is checked against (default: the
                                host of ADDRESS; set it when probing 127.0.0.1 with a
                                certificate for the Service's DNS name) Needs only python3-grpcio: the two messages are encoded by hand (field 1 of each),
so no generated stubs are shipped in the image.
"""

import os
import sys

import grpc

SERVING = 1
STATUS_NAMES = {0: "UNKNOWN", 1: "SERVING", 2: "NOT_SERVING", 3: "SERVICE_UNKNOWN"}


def varint(n):
    out = bytearray()
    while True:
        byte = n & 0x7F
        n >>= 7
        out.append(byte | (0x80 if n else 0))
        if not n:
            return bytes(out)


def encode_request(service):
    """HealthCheckRequest{service}: field 1, wire type 2 (length-delimited)."""
    data = service.encode("utf-8")
    return b"\x0a" + varint(len(data)) + data if data else b""


def decode_status(message):
    """HealthCheckResponse.status (field 1, varint); 0 when absent. Other fields are skipped."""
    pos, status = 0, 0
    while pos < len(message):
        key, pos = read_varint(message, pos)
        field, wire = key >> 3, key & 7
        if wire == 0:
            value, pos = read_varint(message, pos)
            if field == 1:
                status = value
        elif wire == 2:
            length, pos = read_varint(message, pos)
            pos += length
        elif wire == 5:
            pos += 4
        elif wire == 1:
            pos += 8
        else:
            raise ValueError(f"unexpected wire type {wire}")
    return status


def read_varint(data, pos):
    shift, value = 0, 0
    while True:
        if pos >= len(data):
            raise ValueError("truncated varint")
        byte = data[pos]
        pos += 1
        value |= (byte & 0x7F) << shift
        if not byte & 0x80:
            return value, pos
        shift += 7


def read(path):
    with open(path, "rb") as f:
        return f.read()


def open_channel(address):
    ca = os.environ.get("DOG_HEALTH_TLS_CA", "")
    if not ca:
        return grpc.insecure_channel(address)
    cert, key = os.environ.get("DOG_HEALTH_TLS_CERT", ""), os.environ.get("DOG_HEALTH_TLS_KEY", "")
    creds = grpc.ssl_channel_credentials(
        root_certificates=read(ca), private_key=read(key) if key else None,
        certificate_chain=read(cert) if cert else None)
    name = os.environ.get("DOG_HEALTH_TLS_SERVER_NAME", "")
    options = [("grpc.ssl_target_name_override", name)] if name else []
    return grpc.secure_channel(address, creds, options)


def main(argv):
    address = argv[1] if len(argv) > 1 else os.environ.get("DOG_HEALTH_ADDRESS", "127.0.0.1:50051")
    service = argv[2] if len(argv) > 2 else os.environ.get("DOG_HEALTH_SERVICE",
                                                           "dog.v1.DogInference")
    timeout_s = float(os.environ.get("DOG_HEALTH_TIMEOUT_S", "3"))
    with open_channel(address) as channel:
        check = channel.unary_unary("/grpc.health.v1.Health/Check")
        try:
            reply = check(encode_request(service), timeout=timeout_s)
        except grpc.RpcError as e:
            print(f"unhealthy: {address} {service!r}: {e.code().name} {e.details()}")
            return 1
    status = decode_status(reply)
    print(f"{address} {service!r}: {STATUS_NAMES.get(status, status)}")
    return 0 if status == SERVING else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv))
