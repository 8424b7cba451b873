//! Parquet access through the arrow reader: columns of a file as flat Rust vectors.

use std::fs::File;
use std::path::Path;
use std::sync::Arc;

use anyhow::{Context, bail};
use arrow_array::cast::AsArray;
use arrow_array::types::{Float32Type, Int64Type};
use arrow_array::{Array, ArrayRef, RecordBatch};
use arrow_schema::DataType;
use parquet::arrow::ProjectionMask;
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;

/// Reads `columns` (all when None) of a parquet file into record batches.
pub fn read(path: &Path, columns: Option<&[&str]>) -> anyhow::Result<Vec<RecordBatch>> {
    let file = File::open(path).with_context(|| format!("{}: cannot open", path.display()))?;
    let mut b =
        ParquetRecordBatchReaderBuilder::try_new(file).with_context(|| format!("{}: not a readable parquet file", path.display()))?;
    if let Some(cols) = columns {
        let schema = b.schema().clone();
        let mut idx = Vec::new();
        for c in cols {
            idx.push(schema.index_of(c).map_err(|_| anyhow::anyhow!("{}: no column '{c}'", path.display()))?);
        }
        let mask = ProjectionMask::roots(b.parquet_schema(), idx);
        b = b.with_projection(mask);
    }
    let reader = b.with_batch_size(8192).build().with_context(|| format!("{}: cannot read", path.display()))?;
    reader.collect::<Result<Vec<_>, _>>().with_context(|| format!("{}: corrupt data", path.display()))
}

/// Column names of a parquet file.
pub fn column_names(path: &Path) -> anyhow::Result<Vec<String>> {
    let file = File::open(path).with_context(|| format!("{}: cannot open", path.display()))?;
    let b = ParquetRecordBatchReaderBuilder::try_new(file).with_context(|| format!("{}: not a readable parquet file", path.display()))?;
    Ok(b.schema().fields().iter().map(|f| f.name().clone()).collect())
}

fn column<'a>(batch: &'a RecordBatch, name: &str, path: &Path) -> anyhow::Result<&'a ArrayRef> {
    batch.column_by_name(name).with_context(|| format!("{}: no column '{name}'", path.display()))
}

/// A scalar integer column, concatenated over batches.
pub fn i64_column(batches: &[RecordBatch], name: &str, path: &Path) -> anyhow::Result<Vec<i64>> {
    let mut out = Vec::new();
    for b in batches {
        let c = arrow_cast::cast(column(b, name, path)?, &DataType::Int64)
            .with_context(|| format!("{}: column '{name}' is not an integer column", path.display()))?;
        let a = c.as_primitive::<Int64Type>();
        anyhow::ensure!(a.null_count() == 0, "{}: column '{name}' has nulls", path.display());
        out.extend_from_slice(a.values());
    }
    Ok(out)
}

/// A numeric column (scalar or fixed-width list), flattened to f32; returns (values, width).
pub fn f32_column(batches: &[RecordBatch], name: &str, path: &Path) -> anyhow::Result<(Vec<f32>, usize)> {
    let (mut out, mut rows) = (Vec::new(), 0usize);
    for b in batches {
        let c = column(b, name, path)?;
        rows += c.len();
        anyhow::ensure!(c.null_count() == 0, "{}: column '{name}' has nulls", path.display());
        let values = match c.data_type() {
            DataType::FixedSizeList(..) => c.as_fixed_size_list().values().slice(
                c.offset() * c.as_fixed_size_list().value_length() as usize,
                c.len() * c.as_fixed_size_list().value_length() as usize,
            ),
            DataType::List(_) => {
                let l = c.as_list::<i32>();
                let (s, e) = (l.value_offsets()[0] as usize, l.value_offsets()[l.len()] as usize);
                l.values().slice(s, e - s)
            }
            DataType::LargeList(_) => {
                let l = c.as_list::<i64>();
                let (s, e) = (l.value_offsets()[0] as usize, l.value_offsets()[l.len()] as usize);
                l.values().slice(s, e - s)
            }
            _ => c.clone(),
        };
        let v = arrow_cast::cast(&values, &DataType::Float32)
            .with_context(|| format!("{}: column '{name}' ({}) is not numeric", path.display(), c.data_type()))?;
        out.extend_from_slice(v.as_primitive::<Float32Type>().values());
    }
    if rows == 0 {
        return Ok((out, 0));
    }
    if out.len() % rows != 0 {
        bail!("{}: column '{name}' has rows of different lengths", path.display());
    }
    let width = out.len() / rows;
    Ok((out, width))
}

/// A string column (utf8 or large utf8).
pub fn string_column(batches: &[RecordBatch], name: &str, path: &Path) -> anyhow::Result<Vec<String>> {
    let mut out = Vec::new();
    for b in batches {
        let c = arrow_cast::cast(column(b, name, path)?, &DataType::Utf8)
            .with_context(|| format!("{}: column '{name}' is not a string column", path.display()))?;
        let a = c.as_string::<i32>();
        out.extend((0..a.len()).map(|i| a.value(i).to_string()));
    }
    Ok(out)
}

/// A list-of-strings column (the episodes' `tasks`).
pub fn string_list_column(batches: &[RecordBatch], name: &str, path: &Path) -> anyhow::Result<Vec<Vec<String>>> {
    let mut out = Vec::new();
    for b in batches {
        let c = column(b, name, path)?;
        let lists: Arc<dyn Array> = arrow_cast::cast(c, &DataType::List(Arc::new(arrow_schema::Field::new("item", DataType::Utf8, true))))
            .with_context(|| format!("{}: column '{name}' is not a list of strings", path.display()))?;
        let l = lists.as_list::<i32>();
        for i in 0..l.len() {
            let v = l.value(i);
            let s = v.as_string::<i32>();
            out.push((0..s.len()).map(|j| s.value(j).to_string()).collect());
        }
    }
    Ok(out)
}

/// The PNG bytes of an `image` feature (struct {bytes, path}) per row.
pub fn image_bytes(batches: &[RecordBatch], name: &str, path: &Path) -> anyhow::Result<Vec<Vec<u8>>> {
    let mut out = Vec::new();
    for b in batches {
        let c = column(b, name, path)?;
        let DataType::Struct(_) = c.data_type() else {
            bail!("{}: image column '{name}' is {}, expected struct {{bytes, path}}", path.display(), c.data_type());
        };
        let s = c.as_struct();
        let bytes = s.column_by_name("bytes").with_context(|| format!("{}: image column '{name}' has no 'bytes' field", path.display()))?;
        let bytes = arrow_cast::cast(bytes, &DataType::Binary)?;
        let bin = bytes.as_binary::<i32>();
        for i in 0..bin.len() {
            anyhow::ensure!(
                !bin.is_null(i),
                "{}: image column '{name}' row {i} has no bytes (external image files are not supported)",
                path.display()
            );
            out.push(bin.value(i).to_vec());
        }
    }
    Ok(out)
}
