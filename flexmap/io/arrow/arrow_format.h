#pragma once
// Constants of the Arrow IPC format (Schema.fbs, Message.fbs, File.fbs of the Arrow
// specification) shared by the reader and the writer: flatbuffer field ids and enum values.
#include <cstdint>

namespace flexmap::io::arrow::format {

inline constexpr char kMagic[] = "ARROW1";  // 6 bytes, padded to 8 at the start of a file
inline constexpr uint32_t kContinuation = 0xFFFFFFFFu;

// MetadataVersion
inline constexpr int16_t kV4 = 3, kV5 = 4;
// MessageHeader union
inline constexpr uint8_t kHeaderSchema = 1, kHeaderDictionaryBatch = 2, kHeaderRecordBatch = 3;
// Type union
enum TypeId : uint8_t {
  kNone = 0,
  kNull = 1,
  kInt = 2,
  kFloatingPoint = 3,
  kBinary = 4,
  kUtf8 = 5,
  kBool = 6,
  kDecimal = 7,
  kDate = 8,
  kTime = 9,
  kTimestamp = 10,
  kInterval = 11,
  kList = 12,
  kStruct = 13,
  kUnion = 14,
  kFixedSizeBinary = 15,
  kFixedSizeList = 16,
  kMap = 17,
  kDuration = 18,
  kLargeBinary = 19,
  kLargeUtf8 = 20,
  kLargeList = 21,
  kRunEndEncoded = 22,
  kBinaryView = 23,
  kUtf8View = 24,
  kListView = 25,
  kLargeListView = 26,
};
// FloatingPoint.precision
inline constexpr int16_t kHalf = 0, kSingle = 1, kDouble = 2;
// CompressionType / BodyCompressionMethod
inline constexpr int8_t kLz4Frame = 0, kZstd = 1, kMethodBuffer = 0;

// Field ids of the tables used.
namespace footer {
inline constexpr int kVersion = 0, kSchema = 1, kDictionaries = 2, kRecordBatches = 3;
}
namespace schema {
inline constexpr int kEndianness = 0, kFields = 1;
}
namespace field {
inline constexpr int kName = 0, kNullable = 1, kTypeType = 2, kType = 3, kDictionary = 4, kChildren = 5;
}
namespace int_type {
inline constexpr int kBitWidth = 0, kIsSigned = 1;
}
namespace float_type {
inline constexpr int kPrecision = 0;
}
namespace message {
inline constexpr int kVersion = 0, kHeaderType = 1, kHeader = 2, kBodyLength = 3;
}
namespace record_batch {
inline constexpr int kLength = 0, kNodes = 1, kBuffers = 2, kCompression = 3, kVariadicCounts = 4;
}
namespace compression {
inline constexpr int kCodec = 0, kMethod = 1;
}

// Struct sizes: Block {int64 offset, int32 metaDataLength, pad, int64 bodyLength},
// FieldNode {int64 length, int64 null_count}, Buffer {int64 offset, int64 length}.
inline constexpr size_t kBlockSize = 24, kFieldNodeSize = 16, kBufferSize = 16;

const char* type_id_name(uint8_t id);  // "Timestamp", "List", ... (arrow_reader.cpp)
bool is_nested(uint8_t id);

}  // namespace flexmap::io::arrow::format
