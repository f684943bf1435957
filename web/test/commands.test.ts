import { describe, expect, it } from "vitest";
import { fromBinary } from "@bufbuild/protobuf";
import { encodeCommand } from "../src/app/connection.js";
import { ClientMessageSchema } from "../src/gen/myolive/v1/live_pb.js";
import { mayOperate, parseRole } from "../src/shared/session.js";

describe("commands and roles", () => {
  it("encodes Reinitialize as ClientMessage{command:{reinitialize:{}}}", () => {
    const bytes = encodeCommand({ case: "reinitialize", value: {} });
    expect(Array.from(bytes)).toEqual([0x12, 0x02, 0x1a, 0x00]); // field 2 (command) { field 3 (reinitialize) {} }
    const m = fromBinary(ClientMessageSchema, bytes);
    expect(m.kind.case).toBe("command");
    if (m.kind.case === "command") expect(m.kind.value.kind.case).toBe("reinitialize");
  });

  it("gives unknown roles the least privilege", () => {
    expect(parseRole("operator")).toBe("operator");
    expect(parseRole("reviewer")).toBe("reviewer");
    expect(parseRole("admin")).toBe("admin");
    expect(parseRole("admin?")).toBe("reviewer");
    expect(parseRole(undefined)).toBe("reviewer");
    expect(mayOperate("operator")).toBe(true);
    expect(mayOperate("admin")).toBe(true); // the server refuses commands only to reviewers
    expect(mayOperate("reviewer")).toBe(false);
  });
});
